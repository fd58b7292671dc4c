"""Data model: pieces, sides, placements and solutions, with JSON read/write.

The same versioned JSON format (``jigsolve-solution/1``) holds a solver's
answer and a generator's ground truth, so that :mod:`jigsolve.score` can
compare the two directly.

Conventions
-----------
* Image coordinates: pixels, x to the right, y down, origin at the centre of
  the top-left pixel.
* A piece's ``corners`` are its four breakpoints (Burdea & Wolfson, II-B 4)
  in counter-clockwise order *as seen on screen*; side ``k`` runs from corner
  ``k`` to corner ``k + 1``.  For an upright piece in the assembled puzzle the
  order is: corner 0 top-left, 1 bottom-left, 2 bottom-right, 3 top-right, so
  that sides 0..3 are left, bottom, right, top.
* A placement's ``transform`` is a 2 x 3 affine matrix ``[[a, b, tx], [c, d,
  ty]]`` mapping the piece's *source* pixels into the assembled picture.  It is
  a rotation (a mirror too, for scans of piece backs) plus a translation,
  times the piece's ``scale`` when its photo was taken at another scale.
  ``rotation_deg`` is the angle of that rotation, in degrees in [0, 360),
  clockwise as seen on screen (positive from +x towards +y).
* Row 0, column 0 is the top-left cell of the assembled puzzle.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

__all__ = ["piece_kind_from_sides", "Side", "Piece", "Placement", "PuzzleSolution", "Solution",
           "piece_to_dict", "piece_from_dict", "solution_to_dict", "solution_from_dict", "write_solution",
           "read_solution"]

FORMAT = "jigsolve-solution/1"

SIDE_KINDS = ("flat", "tab", "blank")
PIECE_KINDS = ("corner", "edge", "interior")


def _frozen_array(values: Any, shape_tail: tuple[int, ...], name: str) -> np.ndarray:
    """Return ``values`` as a read-only float array whose trailing shape is fixed."""
    arr = np.array(values, dtype=float)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        raise ValueError(f"{name} must have shape (n, {', '.join(map(str, shape_tail))}), got {arr.shape}")
    arr.setflags(write=False)
    return arr


def piece_kind_from_sides(side_kinds: Iterable[str]) -> str:
    """Classify a piece by its number of flat (frame) sides.

    Two flat sides make a corner piece, one an edge piece, none an interior
    piece (Burdea & Wolfson, II-B 6: frame pieces are marked by their straight
    sides).

    Parameters
    ----------
    side_kinds : iterable of str
        Each side's class: "flat", "tab" or "blank".

    Returns
    -------
    str
        "corner", "edge" or "interior".
    """
    flats = sum(1 for k in side_kinds if k == "flat")
    if flats >= 2:
        return "corner"
    return "edge" if flats == 1 else "interior"


@dataclass(frozen=True, eq=False)
class Side:
    """One of a piece's four sides.

    Parameters
    ----------
    kind : {'flat', 'tab', 'blank'}
        Class of the side: straight frame side, outward tab or inward blank.
    points : ndarray of shape (n, 2), optional
        Sample points at equal arclength, in the piece-local frame (pixels of
        the common scale, see ``Piece.scale``).
    arclength : float, optional
        Length of the side along the boundary, in the same pixels.
    colours : ndarray of shape (n, 3), optional
        The scan's colour just inside the piece at each sample point, CIE Lab
        (L 0-100): the picture along the side, for the picture cue
        (:mod:`jigsolve.match.picture`).
    strip : ndarray of shape (n, d, 3), optional
        Lab colours at each sample point at ``d`` depths inside the piece
        (``VisionConfig.strip_depths_px``): the picture's gradients along the side, for the
        seam compatibility (:func:`jigsolve.match.picture.gradient_compatibility`).
    """

    kind: str
    points: np.ndarray | None = None
    arclength: float | None = None
    colours: np.ndarray | None = None
    strip: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.kind not in SIDE_KINDS:
            raise ValueError(f"side kind must be one of {SIDE_KINDS}, got {self.kind!r}")
        if self.points is not None:
            object.__setattr__(self, "points", _frozen_array(self.points, (2,), "side points"))
        if self.colours is not None:
            object.__setattr__(self, "colours", _frozen_array(self.colours, (3,), "side colours"))
            if self.points is not None and len(self.colours) != len(self.points):
                raise ValueError(f"side colours: {len(self.colours)} for {len(self.points)} sample points")
        if self.strip is not None:
            arr = np.array(self.strip, dtype=float)
            if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[1] < 1:
                raise ValueError(f"side strip must have shape (n, depths, 3), got {arr.shape}")
            if self.points is not None and len(arr) != len(self.points):
                raise ValueError(f"side strip: {len(arr)} for {len(self.points)} sample points")
            arr.setflags(write=False)
            object.__setattr__(self, "strip", arr)


@dataclass(frozen=True, eq=False)
class Piece:
    """A piece found in (or generated for) a source image.

    Parameters
    ----------
    id : int
        Identifier, unique within one solution.
    source : str
        The image path as the user gave it.
    centroid : tuple of float
        Centroid of the piece's area in source pixels (x, y).
    corners : ndarray of shape (4, 2)
        The four breakpoints in source pixels, counter-clockwise on screen.
    sides : tuple of Side
        The four sides; side k runs from corner k to corner k + 1.
    outline : ndarray of shape (n, 2), optional
        Closed boundary polygon in source pixels (first point not repeated).
    back : bool
        The scan shows the piece's back, a mirror image of its front; corners
        and sides are as seen on the scan (see
        :func:`jigsolve.vision.sides.front_view_sides`).
    scale : float
        The size of one source pixel in the common scale of all pieces (1 but
        for photos taken at another distance than the rest): side points and
        arclengths are in the common scale, centroid, corners and outline in
        source pixels.
    """

    id: int
    source: str
    centroid: tuple[float, float]
    corners: np.ndarray
    sides: tuple[Side, ...]
    outline: np.ndarray | None = None
    back: bool = False
    scale: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centroid", (float(self.centroid[0]), float(self.centroid[1])))
        object.__setattr__(self, "corners", _frozen_array(self.corners, (2,), "corners"))
        if len(self.corners) != 4:
            raise ValueError(f"piece {self.id}: need 4 corners, got {len(self.corners)}")
        sides = tuple(s if isinstance(s, Side) else Side(s) for s in self.sides)
        if len(sides) != 4:
            raise ValueError(f"piece {self.id}: need 4 sides, got {len(sides)}")
        object.__setattr__(self, "sides", sides)
        if self.outline is not None:
            object.__setattr__(self, "outline", _frozen_array(self.outline, (2,), "outline"))
        object.__setattr__(self, "scale", float(self.scale))
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"piece {self.id}: scale must be a positive number, got {self.scale}")

    @property
    def kind(self) -> str:
        """'corner', 'edge' or 'interior', from the number of flat sides."""
        return piece_kind_from_sides(s.kind for s in self.sides)


@dataclass(frozen=True, eq=False)
class Placement:
    """Where a piece goes: its cell and its rigid transform into the picture."""

    piece: int
    row: int
    col: int
    transform: np.ndarray  # 2 x 3, source pixels -> assembled picture

    def __post_init__(self) -> None:
        t = np.array(self.transform, dtype=float)
        if t.shape != (2, 3):
            raise ValueError(f"placement of piece {self.piece}: transform must be 2 x 3, got {t.shape}")
        t.setflags(write=False)
        object.__setattr__(self, "transform", t)

    @property
    def rotation_deg(self) -> float:
        """Rotation angle of the transform, degrees in [0, 360), clockwise on screen."""
        a, c = self.transform[0, 0], self.transform[1, 0]
        return math.degrees(math.atan2(c, a)) % 360.0

    @property
    def mirrored(self) -> bool:
        """True when the transform reflects (the piece was scanned from its back)."""
        return float(np.linalg.det(self.transform[:, :2])) < 0


@dataclass(frozen=True, eq=False)
class PuzzleSolution:
    """One assembled (or true) puzzle: its grid size and placements."""

    rows: int
    cols: int
    placements: tuple[Placement, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "placements", tuple(self.placements))
        for p in self.placements:
            if not (0 <= p.row < self.rows and 0 <= p.col < self.cols):
                raise ValueError(
                    f"piece {p.piece} placed at row {p.row}, col {p.col}, outside the {self.rows} x {self.cols} grid"
                )


@dataclass(frozen=True, eq=False)
class Solution:
    """A full answer (or ground truth): puzzles, pieces, and what was left out."""

    puzzles: tuple[PuzzleSolution, ...]
    pieces: tuple[Piece, ...]
    unplaced: tuple[dict, ...] = ()
    rejected: tuple[dict, ...] = ()
    stats: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("puzzles", "pieces", "unplaced", "rejected"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        ids = [p.id for p in self.pieces]
        if len(set(ids)) != len(ids):
            raise ValueError("piece ids must be unique")

    def piece_by_id(self) -> dict[int, Piece]:
        """The pieces keyed by their ids.

        Returns
        -------
        dict of int to Piece
        """
        return {p.id: p for p in self.pieces}


# ---------------------------------------------------------------- JSON -----

def _round(a: Any, nd: int = 3, arrays: bool = False) -> list | np.ndarray:
    r = np.round(np.asarray(a, dtype=float), nd)
    return r if arrays else r.tolist()


def piece_to_dict(p: Piece, with_outline: bool = True, arrays: bool = False) -> dict:
    """A piece as its ``jigsolve-solution/1`` dictionary.

    Parameters
    ----------
    p : Piece
    with_outline : bool
        Write the outline too (it is most of the file's size).
    arrays : bool
        Leave the coordinates as rounded NumPy arrays instead of lists, for a serialiser that writes
        arrays itself (orjson): making the lists is most of the cost of a large solution.

    Returns
    -------
    dict
        Plain JSON types (or arrays), coordinates rounded to a thousandth of a pixel.
    """
    rnd = functools.partial(_round, arrays=arrays)
    d: dict[str, Any] = {
        "id": p.id,
        "source": p.source,
        "centroid": rnd(p.centroid),
        "kind": p.kind,
        "corners": rnd(p.corners),
        "sides": [s.kind for s in p.sides],
    }
    if p.back:
        d["back"] = True
    if p.scale != 1.0:
        d["scale"] = round(p.scale, 6)
    if with_outline and p.outline is not None:
        d["outline"] = rnd(p.outline, 2)
    if any(s.points is not None for s in p.sides):
        d["side_points"] = [None if s.points is None else rnd(s.points) for s in p.sides]
        d["side_arclength"] = [s.arclength for s in p.sides]
    if any(s.colours is not None for s in p.sides):
        d["side_colours"] = [None if s.colours is None else rnd(s.colours, 1) for s in p.sides]
    if any(s.strip is not None for s in p.sides):
        d["side_strips"] = [None if s.strip is None else rnd(s.strip, 1) for s in p.sides]
    return d


def piece_from_dict(d: dict) -> Piece:
    """A piece from its ``jigsolve-solution/1`` dictionary.

    Parameters
    ----------
    d : dict
        As :func:`piece_to_dict` writes it; validated by :mod:`jigsolve.schema`
        first when read from a file.

    Returns
    -------
    Piece

    Raises
    ------
    ValueError
        When the stated ``kind`` disagrees with the sides.
    """
    pts = d.get("side_points") or [None] * 4
    arcs = d.get("side_arclength") or [None] * 4
    cols = d.get("side_colours") or [None] * 4
    strips = d.get("side_strips") or [None] * 4
    sides = tuple(Side(k, points=pt, arclength=a, colours=c, strip=st)
                  for k, pt, a, c, st in zip(d["sides"], pts, arcs, cols, strips))
    piece = Piece(
        id=int(d["id"]),
        source=str(d["source"]),
        centroid=tuple(d["centroid"]),
        corners=d["corners"],
        sides=sides,
        outline=d.get("outline"),
        back=bool(d.get("back", False)),
        scale=float(d.get("scale", 1.0)),
    )
    if "kind" in d and d["kind"] != piece.kind:
        raise ValueError(f"piece {piece.id}: kind {d['kind']!r} disagrees with its sides {d['sides']}")
    return piece


def solution_to_dict(sol: Solution, with_outline: bool = True, arrays: bool = False) -> dict:
    """Serialise ``sol`` to the ``jigsolve-solution/1`` dictionary.

    Parameters
    ----------
    sol : Solution
    with_outline : bool
        Include each piece's outline.
    arrays : bool
        Coordinates as rounded NumPy arrays (see :func:`piece_to_dict`).

    Returns
    -------
    dict
        JSON-ready.
    """
    return {
        "format": FORMAT,
        "puzzles": [
            {
                "rows": pz.rows,
                "cols": pz.cols,
                "placements": [
                    {
                        "piece": pl.piece,
                        "row": pl.row,
                        "col": pl.col,
                        "rotation_deg": round(pl.rotation_deg, 4),
                        "transform": _round(pl.transform, 6),
                    }
                    for pl in pz.placements
                ],
            }
            for pz in sol.puzzles
        ],
        "pieces": [piece_to_dict(p, with_outline, arrays) for p in sol.pieces],
        "unplaced": list(sol.unplaced),
        "rejected": list(sol.rejected),
        "stats": sol.stats,
    }


def solution_from_dict(d: dict) -> Solution:
    """Build a :class:`Solution` from a ``jigsolve-solution/1`` dictionary.

    Parameters
    ----------
    d : dict
        A decoded document (see :func:`jigsolve.schema.validate_solution` for its checks).

    Returns
    -------
    Solution

    Raises
    ------
    ValueError, KeyError, TypeError
        When the document is not well formed.
    """
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise ValueError(f"not a {FORMAT} document (format: {got!r})")
    puzzles = tuple(
        PuzzleSolution(
            rows=int(pz["rows"]),
            cols=int(pz["cols"]),
            placements=tuple(
                Placement(piece=int(pl["piece"]), row=int(pl["row"]), col=int(pl["col"]), transform=pl["transform"])
                for pl in pz["placements"]
            ),
        )
        for pz in d.get("puzzles", [])
    )
    return Solution(
        puzzles=puzzles,
        pieces=tuple(piece_from_dict(p) for p in d.get("pieces", [])),
        unplaced=tuple(d.get("unplaced", [])),
        rejected=tuple(d.get("rejected", [])),
        stats=dict(d.get("stats", {})),
    )


def write_solution(sol: Solution, path: str | Path, with_outline: bool = True) -> None:
    """Write ``sol`` as ``jigsolve-solution/1`` JSON to ``path``, whole or not at all.

    Parameters
    ----------
    sol : Solution
    path : str or Path
    with_outline : bool
        Include each piece's outline.

    Raises
    ------
    jigsolve.files.OutputError
        Naming the path when it cannot be written.
    """
    from .files import write_bytes_atomic

    write_bytes_atomic(path, json_bytes(solution_to_dict(sol, with_outline, arrays=True)))


def json_bytes(data: Any) -> bytes:
    """``data`` as compact JSON bytes ending in a newline, NumPy arrays and scalars written as numbers.

    The same values as ``json.dumps(data, separators=(",", ":"))``, about ten times faster (orjson): a
    1000-piece solution in 0.3 s instead of 3.3 s. Text is written as UTF-8, keys that are not strings as
    their ``str``, a NaN as ``null``. Text orjson refuses (a file name that is not valid UTF-8, kept by
    Python as surrogates) goes through :func:`json.dumps` instead.
    """
    import orjson

    try:
        return orjson.dumps(data, option=orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS
                            | orjson.OPT_APPEND_NEWLINE)
    except orjson.JSONEncodeError:
        return (json.dumps(data, separators=(",", ":"), default=_plain) + "\n").encode("utf-8")


def _plain(o: Any) -> Any:
    """A NumPy array or scalar as the standard library's JSON writes it; anything else is refused, as there."""
    if isinstance(o, (np.ndarray, np.generic)):
        return o.tolist()
    raise TypeError(f"Object of type {type(o).__name__} is not JSON serializable")


def json_loads(raw: bytes) -> Any:
    """JSON ``raw`` decoded: by orjson, or by :func:`json.loads` for what orjson refuses (NaN, numbers beyond
    64 bits), so that any file the standard library reads is read, and its errors are the standard ones."""
    import orjson

    try:
        return orjson.loads(raw)
    except orjson.JSONDecodeError:
        return json.loads(raw.decode("utf-8"))


MAX_JSON_BYTES = 2 ** 31   # 2 GiB: far above the largest solution jigsolve writes (a 1000-piece one: ~60 MB)


def read_solution(path: str | Path) -> Solution:
    """Read a solution or ground-truth JSON file, validated (:mod:`jigsolve.schema`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Solution

    Raises
    ------
    ValueError
        One line naming the file and what is wrong with it.
    """
    from .schema import validate_solution

    path = Path(path)
    try:
        if path.is_dir():
            raise ValueError(f"{path}: is a folder, not a JSON file")
        if path.stat().st_size > MAX_JSON_BYTES:
            raise ValueError(f"{path}: {path.stat().st_size / 2 ** 30:.1f} GiB, larger than any solution "
                             f"({MAX_JSON_BYTES / 2 ** 30:.0f} GiB at most)")
        data = json_loads(path.read_bytes())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except PermissionError:
        raise ValueError(f"{path}: not readable (permission denied)") from None
    except RecursionError:
        raise ValueError(f"{path}: not readable JSON (nested too deeply)") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:   # JSONDecodeError, a 5000-digit number
        msg = str(e)
        raise ValueError(msg if msg.startswith(str(path)) else f"{path}: not readable JSON ({msg[:200]})") from None
    try:
        return solution_from_dict(validate_solution(data))
    except RecursionError:
        raise ValueError(f"{path}: nested too deeply") from None
    except (KeyError, TypeError, ValueError, OverflowError) as e:
        raise ValueError(f"{path}: {e}") from None
