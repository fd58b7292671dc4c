"""Placeholder package for the vision stage (later issues)."""
