"""Placeholder package for the robot stage (later issues)."""
