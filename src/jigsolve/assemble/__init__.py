"""Placeholder package for the assemble stage (later issues)."""
