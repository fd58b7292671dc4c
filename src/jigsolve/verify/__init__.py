"""Placeholder package for the verify stage (later issues)."""
