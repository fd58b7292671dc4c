"""The ``jigsolve-solution/1`` JSON format as a schema: every document is checked before it is used.

One validating reader for the one format that solutions, ground truths and
``pieces.json`` share (:func:`jigsolve.model.read_solution` calls it):
types, finite numbers, the lengths of corners, sides and transforms, integral
and unique ids, one piece per cell, placements inside the grid and of known
pieces, and bounded sizes.  The error names the first bad field by its place
in the document, e.g. ``pieces[3].centroid[1]: Input should be a finite number``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

MAX_GRID = 10_000           # rows or cols of one puzzle
MAX_PIECES = 1_000_000
MAX_POINTS = 10_000_000     # points of one outline or side

Finite = Annotated[float, Field(allow_inf_nan=False)]
Coord = Annotated[float, Field(allow_inf_nan=False, ge=-1e9, le=1e9)]
Point = tuple[Coord, Coord]
Id = Annotated[int, Field(ge=-(2 ** 53), le=2 ** 53)]
Points = Annotated[list[Point], Field(max_length=MAX_POINTS)]
Colour = tuple[Finite, Finite, Finite]
Strip = Annotated[list[Colour], Field(min_length=1, max_length=16)]   # one colour per depth


class _Model(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)


class PlacementDoc(_Model):
    """A placement: a known piece, its cell, its 2 x 3 transform of finite numbers."""

    piece: Id
    row: Annotated[int, Field(ge=0, lt=MAX_GRID)]
    col: Annotated[int, Field(ge=0, lt=MAX_GRID)]
    rotation_deg: Optional[Finite] = None
    transform: tuple[tuple[Coord, Coord, Coord], tuple[Coord, Coord, Coord]]


class PuzzleDoc(_Model):
    """A puzzle: its grid and placements, one piece per cell, every cell inside the grid."""

    rows: Annotated[int, Field(ge=1, le=MAX_GRID)]
    cols: Annotated[int, Field(ge=1, le=MAX_GRID)]
    placements: Annotated[list[PlacementDoc], Field(max_length=MAX_PIECES)]

    @model_validator(mode="after")
    def _cells(self) -> "PuzzleDoc":
        seen: dict[tuple[int, int], int] = {}
        for k, pl in enumerate(self.placements):
            if pl.row >= self.rows or pl.col >= self.cols:
                raise ValueError(f"placements[{k}]: piece {pl.piece} at row {pl.row}, col {pl.col} lies outside "
                                 f"the {self.rows} x {self.cols} grid")
            if (pl.row, pl.col) in seen:
                raise ValueError(f"placements[{k}]: pieces {seen[pl.row, pl.col]} and {pl.piece} both placed at "
                                 f"row {pl.row}, col {pl.col}")
            seen[pl.row, pl.col] = pl.piece
        return self


class PieceDoc(_Model):
    """A piece: integral id, source, centroid, four corners and four side kinds, optional outline and side
    samples."""

    id: Id
    source: Annotated[str, Field(max_length=4096)]
    centroid: Point
    kind: Optional[Literal["corner", "edge", "interior"]] = None
    corners: tuple[Point, Point, Point, Point]
    sides: tuple[Literal["flat", "tab", "blank"], Literal["flat", "tab", "blank"],
                 Literal["flat", "tab", "blank"], Literal["flat", "tab", "blank"]]
    back: bool = False
    scale: Annotated[float, Field(allow_inf_nan=False, gt=0, le=1e6)] = 1.0
    outline: Optional[Annotated[Points, Field(min_length=3)]] = None
    side_points: Optional[tuple[Optional[Points], Optional[Points], Optional[Points], Optional[Points]]] = None
    side_arclength: Optional[tuple[Optional[Annotated[float, Field(allow_inf_nan=False, ge=0)]], ...]] = None
    side_colours: Optional[tuple[Optional[list[Colour]], Optional[list[Colour]], Optional[list[Colour]],
                                 Optional[list[Colour]]]] = None
    side_strips: Optional[tuple[Optional[list[Strip]], Optional[list[Strip]], Optional[list[Strip]],
                                Optional[list[Strip]]]] = None

    @model_validator(mode="after")
    def _lengths(self) -> "PieceDoc":
        if self.side_arclength is not None and len(self.side_arclength) != 4:
            raise ValueError(f"side_arclength: need 4 values, got {len(self.side_arclength)}")
        if self.side_points is not None and self.side_colours is not None:
            for k, (p, c) in enumerate(zip(self.side_points, self.side_colours)):
                if p is not None and c is not None and len(p) != len(c):
                    raise ValueError(f"side_colours[{k}]: {len(c)} colours for {len(p)} side points")
        if self.side_points is not None and self.side_strips is not None:
            for k, (p, st) in enumerate(zip(self.side_points, self.side_strips)):
                if p is not None and st is not None and len(p) != len(st):
                    raise ValueError(f"side_strips[{k}]: {len(st)} strip samples for {len(p)} side points")
                if st is not None and len({len(x) for x in st}) > 1:
                    raise ValueError(f"side_strips[{k}]: the samples hold different numbers of depths")
        return self


Size = Annotated[float, Field(allow_inf_nan=False, gt=0, le=1e6)]


class AssemblyStatsDoc(_Model):
    """The assembly's statistics that other commands read (the grid pitch)."""

    pitch_px: Optional[Size] = None       # read by the robot and the verification loop


class StatsDoc(_Model):
    """The statistics that other commands read (the generator's cell size)."""

    piece_px: Size = None                 # absent, or a size (read by the scorer)
    assembly: AssemblyStatsDoc = AssemblyStatsDoc()


class SolutionDoc(_Model):
    """A whole document: unique ids, each piece placed at most once."""

    format: Literal["jigsolve-solution/1"]
    puzzles: Annotated[list[PuzzleDoc], Field(max_length=10_000)] = []
    pieces: Annotated[list[PieceDoc], Field(max_length=MAX_PIECES)] = []
    unplaced: list[dict[str, Any]] = []
    rejected: list[dict[str, Any]] = []
    stats: StatsDoc = StatsDoc()

    @model_validator(mode="after")
    def _ids(self) -> "SolutionDoc":
        ids: set[int] = set()
        for k, p in enumerate(self.pieces):
            if p.id in ids:
                raise ValueError(f"pieces[{k}]: id {p.id} is not unique")
            ids.add(p.id)
        placed: set[int] = set()
        for z, pz in enumerate(self.puzzles):
            for k, pl in enumerate(pz.placements):
                if pl.piece not in ids:
                    raise ValueError(f"puzzles[{z}].placements[{k}]: piece {pl.piece} is not among the pieces")
                if pl.piece in placed:
                    raise ValueError(f"puzzles[{z}].placements[{k}]: piece {pl.piece} is placed twice")
                placed.add(pl.piece)
        return self


def _where(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def validate_solution(data: Any) -> dict:
    """Check a decoded ``jigsolve-solution/1`` document; return it unchanged.

    Parameters
    ----------
    data : object
        The result of ``json.loads`` on the file.

    Returns
    -------
    dict
        ``data`` itself, known to be well formed.

    Raises
    ------
    ValueError
        One line naming the first bad field and why it is bad.
    """
    if not isinstance(data, dict):
        raise ValueError(f"not a jigsolve-solution/1 document (the top level is a {type(data).__name__}, "
                         "not an object)")
    if data.get("format") != "jigsolve-solution/1":
        raise ValueError(f"not a jigsolve-solution/1 document (format: {data.get('format')!r})")
    try:
        SolutionDoc.model_validate(data)
    except ValidationError as e:
        err = e.errors(include_url=False)[0]
        where = _where(err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        n = e.error_count()
        more = f" (and {n - 1} more problems)" if n > 1 else ""
        raise ValueError(f"{where + ': ' if where else ''}{msg}{more}") from None
    return data
