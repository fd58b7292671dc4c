"""jigsolve: solve apictorial jigsaw puzzles from scans of the loose pieces (after Burdea & Wolfson, 1989).

The public API, each one call from scans to an answer (see :mod:`jigsolve.api`):

- :func:`solve` — the main job: pieces found, matched, framed and assembled; returns a :class:`Result`.
- :func:`inspect` — the vision stage alone: pieces, breakpoints and sides.
- :func:`match` — the local matching of every pair of sides.
- :func:`make_verifier` — a verifier for the loop of Fig. 1 (``solve(verify=...)``): the robot, a person, a truth.
- :mod:`jigsolve.outputs` — solution.json, the images and the report written from a Result.
"""

__version__ = "0.1.0"

_API = ("solve", "inspect", "match", "Result", "SolveConfig", "InputError", "make_verifier")
__all__ = [*_API, "__version__"]


def __getattr__(name: str):
    """The API is imported on first use, so that ``jigsolve --help`` starts without NumPy and OpenCV."""
    if name in _API:
        from . import api

        return getattr(api, name)
    if name == "outputs":
        import importlib

        return importlib.import_module(".outputs", __name__)
    raise AttributeError(f"module 'jigsolve' has no attribute {name!r}")
