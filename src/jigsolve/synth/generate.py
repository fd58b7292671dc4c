"""Synthetic puzzles with ground truth: cut, lay out on sheets, scan, write.

``make_synth`` is pure and cheap (geometry and layout only); sheets are
rendered one at a time by :meth:`SynthSet.render_sheet`, so that a
thousand-piece set never has to sit in memory at once.  Everything is
reproducible from the seed: the cut of puzzle k uses the stream
``(seed, k)`` and the scan of sheet i the stream ``(seed, "sheet", i)``, so
changing scan options never changes the cut.
"""

from __future__ import annotations

import math
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
from shapely.geometry import Polygon

from ..files import write_image, write_text_atomic
from ..parallel import process_pool
from ..model import Piece, Placement, PuzzleSolution, Side, Solution, write_solution
from .cut import Cut, CutConfig
from .scan import (FRONT_CARD, BACK_CARD, ScanConfig, apply_pose, cast_shadow, degrade, invert_pose, load_picture,
                   parse_colour, picture_map, render_piece, rigid_pose, shelf_layout)

TRUTH_NAME = "ground_truth.json"
SVG_NAME = "cut.svg"
_SHEET_STREAM = 1_000_003  # spawn key that separates scan randomness from the cuts


@dataclass(frozen=True)
class SynthConfig:
    """Everything that defines a synthetic data set: ``puzzles`` cut alike from ``cut``, or one puzzle a grid
    of ``grids`` ((rows, cols) each, overriding ``cut``'s grid and ``puzzles``)."""

    cut: CutConfig = field(default_factory=CutConfig)
    scan: ScanConfig = field(default_factory=ScanConfig)
    puzzles: int = 1
    seed: int = 0
    cell_mm: float = 25.0  # size of a cell in cut.svg, millimetres
    grids: tuple[tuple[int, int], ...] = ()

    @property
    def cut_configs(self) -> list[CutConfig]:
        """Each puzzle's cut."""
        if not self.grids:
            return [self.cut] * self.puzzles
        return [replace(self.cut, rows=r, cols=c) for r, c in self.grids]

    def __post_init__(self) -> None:
        if self.grids:
            object.__setattr__(self, "puzzles", len(self.grids))
        if not 0 <= self.seed < 2 ** 32:
            raise ValueError(f"seed must be 0 to 2**32 - 1, got {self.seed}")
        if self.puzzles < 1:
            raise ValueError(f"puzzles must be at least 1, got {self.puzzles}")
        if not 0 < self.cell_mm <= 1000:   # NaN too
            raise ValueError(f"cell-mm must be positive, got {self.cell_mm:g}")


@dataclass(frozen=True, eq=False)
class PieceOnSheet:
    """A piece's identity in the truth and its pose on its sheet."""

    id: int
    puzzle: int
    row: int
    col: int
    pose: np.ndarray  # 2 x 3: puzzle pixels -> sheet pixels


@dataclass(frozen=True, eq=False)
class Sheet:
    """One simulated scan: its file name, size (width, height in px) and the pieces on it with their poses."""

    name: str
    size: tuple[int, int]  # (width, height) in pixels
    pieces: tuple[PieceOnSheet, ...]


@dataclass(eq=False)
class SynthSet:
    """A generated data set: the cuts, the sheets' layout and the ground truth."""

    config: SynthConfig
    cuts: list[Cut]
    sheets: list[Sheet]
    truth: Solution

    @property
    def samples_per_side(self) -> int:
        # About two outline points per pixel, so the drawn polygon is smooth.
        return max(200, int(4 * self.config.scan.px))

    def outline_px(self, puzzle: int, row: int, col: int) -> np.ndarray:
        """Outline of a piece in its puzzle's assembled picture, pixels.

        Parameters
        ----------
        puzzle : int
            Index of the puzzle (several when mixed).
        row, col : int
            The piece's cell.

        Returns
        -------
        ndarray
            (n, 2) points, x then y.
        """
        return self.cuts[puzzle].piece_outline(row, col, self.samples_per_side) * self.config.scan.px

    def render_sheet(self, index: int) -> np.ndarray:
        """The simulated scan of one sheet.

        Parameters
        ----------
        index : int
            Index of the sheet in :attr:`sheets`.

        Returns
        -------
        ndarray
            RGB uint8 image.
        """
        cfg = self.config.scan
        sheet = self.sheets[index]
        rng = np.random.default_rng([self.config.seed, _SHEET_STREAM, index])
        w, h = sheet.size
        bg = np.array(parse_colour(cfg.background), np.float32)
        img = np.empty((h, w, 3), np.float32)
        img[:] = bg
        if cfg.noise > 0:  # felt or paper texture of the background
            grain = cv2.GaussianBlur(rng.standard_normal((h, w), dtype=np.float32), (0, 0), 1.5)
            img += grain[..., None] * 3.0 * cfg.noise
        picture = None if cfg.back else load_picture(cfg.picture)
        base = np.array(BACK_CARD if cfg.back else FRONT_CARD, np.float32)
        outlines = [apply_pose(p.pose, self.outline_px(p.puzzle, p.row, p.col)) for p in sheet.pieces]
        for outline_src in outlines:   # every shadow first: a piece is painted over its neighbour's shadow
            cast_shadow(img, outline_src, cfg)
        for p, outline_src in zip(sheet.pieces, outlines):
            pic_map = None
            if picture is not None:
                cut = self.cuts[p.puzzle].cfg
                pic_map = picture_map(picture.shape, cut.cols * cfg.px, cut.rows * cfg.px)
            colour = base + rng.uniform(-4, 4, 3).astype(np.float32) * cfg.noise
            render_piece(img, outline_src, invert_pose(p.pose), colour, picture, pic_map, cfg, rng)
        return degrade(img, cfg, rng)

    def write_sheets(self, out_dir: Path, indices: list[int]) -> list[Path]:
        """Render sheets and write them as PNG files.

        Parameters
        ----------
        out_dir : Path
            An existing folder.
        indices : list of int
            The sheets to render.

        Returns
        -------
        list of Path
            The files written, in the order of ``indices``.
        """
        paths = []
        for i in indices:
            path = out_dir / self.sheets[i].name
            write_image(path, self.render_sheet(i))
            paths.append(path)
        return paths

    def write(self, out_dir: str | Path, progress: Callable[[int, int], None] | None = None,
              workers: int = 1) -> list[Path]:
        """Write the scans, ``ground_truth.json`` and ``cut.svg`` into a folder.

        Parameters
        ----------
        out_dir : str or Path
            Created when missing.
        progress : callable, optional
            ``progress(done, total)`` after each sheet.
        workers : int
            Processes rendering sheets; the images are the same either way, since
            each sheet draws from its own random stream.

        Returns
        -------
        list of Path
            The scans written.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        n = len(self.sheets)
        paths: list[Path] = []
        if workers <= 1 or n == 1:
            for i in range(n):
                paths += self.write_sheets(out, [i])
                if progress:
                    progress(i + 1, n)
        else:
            # Ship only what rendering needs; the truth (with outlines) stays here.
            light = SynthSet(self.config, self.cuts, self.sheets, Solution((), ()))
            with process_pool(workers) as pool:
                futures = [pool.submit(light.write_sheets, out, [i]) for i in range(n)]
                for done, fut in enumerate(as_completed(futures), 1):
                    fut.result()
                    if progress:
                        progress(done, n)
            paths = [out / sh.name for sh in self.sheets]
        write_solution(self.truth, out / TRUTH_NAME)
        write_text_atomic(out / SVG_NAME, cut_svg(self.cuts, self.config.cell_mm))
        return paths


def _pose_for(theta: float, mirror: bool, centroid: np.ndarray, outline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose about the centroid, and the box (min xy, max xy) of the posed outline relative to it."""
    T = rigid_pose(theta, mirror, centroid, np.zeros(2))
    pts = apply_pose(T, outline)
    return T, np.stack([pts.min(axis=0), pts.max(axis=0)])


def _lay_out_sheet(tmp: SynthSet, name: str, chunk: list, rng: np.random.Generator, pieces: list[Piece],
                   placements: dict[int, list[Placement]], per_row: int) -> Sheet:
    """One sheet: its pieces turned at random and laid out on shelves; their truth appended to ``pieces`` and
    ``placements``."""
    scan, px, cuts = tmp.config.scan, tmp.config.scan.px, tmp.cuts
    posed = []
    for pid, (k, r, c) in chunk:
        outline = tmp.outline_px(k, r, c)
        centroid = np.array(Polygon(outline).centroid.coords[0])
        T, box = _pose_for(rng.uniform(0, 2 * np.pi), scan.back, centroid, outline)
        posed.append((pid, k, r, c, T, box, outline, centroid))
    sizes = np.array([box[1] - box[0] for *_, box, _, _ in posed])
    slots, size = shelf_layout(sizes, scan.gap * px, rng, per_row)
    on_sheet = []
    for (pid, k, r, c, T, box, outline, centroid), tl in zip(posed, slots):
        T = T.copy()
        T[:, 2] += tl - box[0]  # move the posed piece's box to its slot
        on_sheet.append(PieceOnSheet(pid, k, r, c, T))
        cut = cuts[k]
        corners_src = apply_pose(T, cut.piece_corners(r, c) * px)
        kinds = cut.side_kinds(r, c)
        if scan.back:  # a mirror reverses the turning sense: keep corners counter-clockwise on screen
            corners_src = corners_src[[0, 3, 2, 1]]
            kinds = kinds[::-1]
        outline_src = apply_pose(T, outline)
        pieces.append(Piece(
            id=pid, source=name, centroid=tuple(apply_pose(T, centroid[None])[0]),
            corners=corners_src, sides=tuple(Side(kd) for kd in kinds),
            outline=outline_src[::8],
        ))
        placements[k].append(Placement(piece=pid, row=r, col=c, transform=invert_pose(T)))
    return Sheet(name, size, tuple(on_sheet))


def make_synth(config: SynthConfig) -> SynthSet:
    """Cut the puzzles, lay the pieces on sheets and build the ground truth (no rendering).

    Parameters
    ----------
    config : SynthConfig

    Returns
    -------
    SynthSet
        The cuts, the sheets' layout and the truth; ``write`` renders and saves them.
    """
    scan = config.scan
    px = scan.px
    cuts = [Cut(cut, np.random.default_rng([config.seed, k])) for k, cut in enumerate(config.cut_configs)]
    rng = np.random.default_rng([config.seed, _SHEET_STREAM])
    cells = [(k, r, c) for k, cut in enumerate(cuts) for (r, c) in cut.cells]
    order = rng.permutation(len(cells))
    cells = [cells[i] for i in order]  # id = position in this shuffled order, so ids reveal nothing

    per_row = max(1, round(math.sqrt(scan.per_sheet / 1.4)))
    n_sheets = math.ceil(len(cells) / scan.per_sheet)
    digits = max(3, len(str(n_sheets)))
    tmp = SynthSet(config, cuts, [], Solution((), ()))
    sheets: list[Sheet] = []
    pieces: list[Piece] = []
    placements: dict[int, list[Placement]] = {k: [] for k in range(config.puzzles)}
    for s in range(n_sheets):
        name = f"scan_{s + 1:0{digits}d}.png"
        chunk = list(enumerate(cells))[s * scan.per_sheet:(s + 1) * scan.per_sheet]
        sheets.append(_lay_out_sheet(tmp, name, chunk, rng, pieces, placements, per_row))

    puzzles = tuple(
        PuzzleSolution(cut.cfg.rows, cut.cfg.cols, tuple(sorted(placements[k], key=lambda p: (p.row, p.col))))
        for k, cut in enumerate(cuts)
    )
    stats = {
        "generator": {
            "seed": config.seed,
            "puzzles": config.puzzles,
            "cut": asdict(config.cut),
            "grids": [list(g) for g in config.grids],
            "scan": asdict(scan),
            "cell_mm": config.cell_mm,
        },
        "piece_px": px,
    }
    truth = Solution(puzzles=puzzles, pieces=tuple(sorted(pieces, key=lambda p: p.id)), stats=stats)
    return SynthSet(config, cuts, sheets, truth)


def cut_svg(cuts: list[Cut], cell_mm: float) -> str:
    """The cut lines of every puzzle as an SVG in millimetres (hairline red, as laser cutters expect).

    Parameters
    ----------
    cuts : list of Cut
    cell_mm : float
        A grid cell's side, mm.

    Returns
    -------
    str
        The SVG document.
    """
    width = max(cut.cfg.cols for cut in cuts) * cell_mm + 2 * cell_mm
    height = sum(cut.cfg.rows + 1 for cut in cuts) * cell_mm + cell_mm
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.2f}mm" height="{height:.2f}mm" '
        f'viewBox="0 0 {width:.2f} {height:.2f}">'
    ]
    oy = cell_mm
    for k, cut in enumerate(cuts):
        parts.append(f'<g id="puzzle-{k}" fill="none" stroke="#ff0000" stroke-width="0.1">')
        parts += [f'<path d="{d}"/>' for d in cut.svg_paths(cell_mm, (cell_mm, oy))]
        parts.append("</g>")
        oy += (cut.cfg.rows + 1) * cell_mm
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def describe(synth: SynthSet) -> dict:
    """A short summary for the terminal and for tests.

    Parameters
    ----------
    synth : SynthSet

    Returns
    -------
    dict
        Pieces, puzzles, sheets and the count of each piece kind.
    """
    kinds = [p.kind for p in synth.truth.pieces]
    return {
        "pieces": len(kinds),
        "puzzles": len(synth.cuts),
        "sheets": len(synth.sheets),
        "corner": kinds.count("corner"),
        "edge": kinds.count("edge"),
        "interior": kinds.count("interior"),
    }

