"""Placeholder package for the match stage (later issues)."""
