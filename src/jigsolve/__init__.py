"""jigsolve: solve apictorial jigsaw puzzles from scans, after Burdea & Wolfson (1989)."""

__version__ = "0.1.0"
