"""Writing what :func:`jigsolve.solve` and :func:`jigsolve.inspect` found: solution.json, images, the report.

Every ``save_*`` function checks the output folder first (it may hold only
earlier outputs of the same kind, replaced only with ``force``), builds the
new outputs in a staging folder and moves them in when all are written
(:func:`jigsolve.files.staged_folder`), so earlier results are never lost to
a failed or interrupted run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..files import (OutputError, is_staging, jpeg_data_url, safe_stem, staged_folder, write_image,
                     write_text_atomic)
from .guide import GuideConfig, guide_data, guide_html
from .report import report_html

__all__ = ["EarlierResults", "is_solve_output", "is_inspect_output", "is_match_output", "is_generated",
           "check_folder", "output_name", "write_overlays", "write_solve", "write_pictures", "save_solve",
           "save_inspect", "write_guide", "GuideConfig"]

SOLVE_OUTPUTS = ("solution.json", "solution.png", "report.html", "guide.html", "pieces.json")
# Each mixed puzzle's outlines on the assembly maps (RGB): told apart at a glance, none the default magenta.
PUZZLE_COLOURS = ((0, 200, 255), (255, 140, 0), (0, 220, 90), (255, 60, 60), (150, 90, 255), (255, 220, 0))
THUMBNAIL_PX = 360   # the inputs' thumbnails on report.html, px of the longer side
INSPECT_OUTPUTS = ("pieces.json",)
MATCH_OUTPUTS = ("pieces.json", "candidates.json")
GENERATED = ("ground_truth.json", "cut.svg")


class EarlierResults(OutputError):
    """The output folder holds earlier results and replacing them was not asked for."""


def is_solve_output(path: Path) -> bool:
    """True for a file ``solve`` writes (and so may replace).

    Parameters
    ----------
    path : Path
        A file in an output folder.

    Returns
    -------
    bool
    """
    if path.name in SOLVE_OUTPUTS:
        return True
    # overlays and maps were PNG before they were JPEG: an earlier run's are replaced too
    return ((path.suffix in (".jpg", ".png") and path.name.startswith(("assembly_map", "overlay_")))
            or (path.suffix == ".png" and path.name.startswith("solution_puzzle_")))


def is_inspect_output(path: Path) -> bool:
    """True for a file ``inspect`` writes.

    Parameters
    ----------
    path : Path
        A file in an output folder.

    Returns
    -------
    bool
    """
    return path.name in INSPECT_OUTPUTS or (path.name.startswith("overlay_") and path.suffix in (".jpg", ".png"))


def is_match_output(path: Path) -> bool:
    """True for a file ``match`` writes.

    Parameters
    ----------
    path : Path
        A file in an output folder.

    Returns
    -------
    bool
    """
    return path.name in MATCH_OUTPUTS


def is_generated(path: Path) -> bool:
    """True for a file ``generate`` writes.

    Parameters
    ----------
    path : Path
        A file in an output folder.

    Returns
    -------
    bool
    """
    return path.name in GENERATED or (path.name.startswith("scan_") and path.suffix == ".png")


def check_folder(out: str | Path, force: bool, is_ours: Callable[[Path], bool]) -> None:
    """Check that ``out`` can take new outputs without losing anything unasked; touch nothing.

    Parameters
    ----------
    out : str or Path
    force : bool
        Earlier outputs may be replaced.
    is_ours : callable
        ``is_ours(path)``: True for an earlier output of the same kind.

    Raises
    ------
    OutputError
        ``out`` is a file, lies under a file, cannot be listed, or holds files that are not ours.
    EarlierResults
        ``out`` holds earlier outputs and ``force`` is False.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output folder {out} is a file")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"output folder {out}: {parent} is a file, not a folder")
            break
    if not out.exists():
        return
    try:
        entries = [p for p in out.iterdir() if not is_staging(p)]
    except OSError as e:
        raise OutputError(f"output folder {out}: {e.strerror or e}") from None
    foreign = [p for p in entries if not is_ours(p)]
    if foreign:
        raise OutputError(f"output folder {out} holds other files (e.g. {foreign[0].name}); choose an empty folder")
    if entries and not force:
        raise EarlierResults(f"output folder {out} already holds earlier results")


def output_name(kind: str, index: int, source: str) -> str:
    """The name of an output made from one input image.

    Parameters
    ----------
    kind : str
        "overlay" or "assembly_map".
    index : int
        The input's place among the inputs, from 0.
    source : str
        The input's path; a safe short form of its name ends the output's name.

    Returns
    -------
    str
        For example ``overlay_001_scan.jpg``: JPEG, a tenth of the PNG's size for a scan (solution.png stays
        lossless).
    """
    return f"{kind}_{index + 1:03d}_{safe_stem(Path(source).name)}.jpg"


def write_overlays(vision, out: Path, images: dict | None = None, pieces: list | None = None) -> list[Path]:
    """One overlay image per input image of a vision result into ``out``.

    Parameters
    ----------
    vision : jigsolve.vision.VisionResult
    out : Path
        An existing folder (the staging folder of :func:`save_solve`).
    images : dict of str to ndarray, optional
        Source -> RGB image, to save reading the scans again.
    pieces : list of Piece, optional
        Drawn instead of the vision stage's pieces, e.g. as the assembly left
        them (breakpoints mended).

    Returns
    -------
    list of Path
        The overlays written, in the order of the inputs.
    """
    from ..vision import draw_overlay, read_image

    drawn = list(vision.solution.pieces) if pieces is None else list(pieces)
    paths = []
    for i, src in enumerate(vision.sources):
        mine = [p for p in drawn if p.source == src]
        rejected = [r for r in vision.solution.rejected if r["source"] == src]
        rgb = images[src] if images is not None else read_image(src)
        path = out / output_name("overlay", i, src)
        write_image(path, draw_overlay(rgb, mine, rejected))
        paths.append(path)
    return paths


def write_solve(result, out: Path) -> list[str]:
    """solution.json, solution.png, the assembly maps, the overlays and report.html of a Result.

    Parameters
    ----------
    result : jigsolve.api.Result
    out : Path
        An existing folder (the staging folder of :func:`save_solve`).

    Returns
    -------
    list of str
        The names written.  ``result.timings`` gains ``write``, the seconds this took.
    """
    import os
    import time
    from concurrent.futures import ThreadPoolExecutor

    from ..model import write_solution
    from ..vision import read_image
    from ..vision.image import fit_within

    t0 = time.perf_counter()
    sol = result.solution
    # OpenCV's decoding, drawing and encoding let go of the GIL: the outputs are made side by side
    with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        images = dict(zip(result.sources, pool.map(read_image, result.sources)))
        json_job = pool.submit(write_solution, sol, out / "solution.json")
        pictures = pool.submit(write_pictures, result, out, images) if sol.puzzles else None
        overlays_job = pool.submit(write_overlays, result.vision, out, images, list(sol.pieces))  # mended shown
        guide = pool.submit(write_guide, result, out, images)
        json_job.result()
        overlays = overlays_job.result()
        names = ["solution.json"] + (pictures.result() if pictures else []) + [p.name for p in overlays]
        names.append(guide.result())
    result.timings["write"] = round(time.perf_counter() - t0, 3)
    thumbs = {src: jpeg_data_url(fit_within(images[src], THUMBNAIL_PX)[0]) for src in result.sources}
    write_text_atomic(out / "report.html", report_html(result, names, [p.name for p in overlays], thumbs))
    return names + ["report.html"]


def write_guide(result, out: Path, images: dict | None = None, cfg: GuideConfig = GuideConfig()) -> str:
    """guide.html of a Result into ``out``: where each piece goes and how it turns (:mod:`.guide`).

    Parameters
    ----------
    result : jigsolve.api.Result
    out : Path
        An existing folder.
    images : dict of str to ndarray, optional
        Source -> RGB image of every input; read when not given.
    cfg : GuideConfig

    Returns
    -------
    str
        The name written.
    """
    from ..vision import read_image

    images = images if images is not None else {src: read_image(src) for src in result.sources}
    write_text_atomic(out / "guide.html", guide_html(guide_data(result, images, cfg)))
    return "guide.html"


def write_pictures(result, out: Path, images: dict) -> list[str]:
    """The assembled picture (solution.png) and one assembly map per scan: each piece's cell and turn.

    Parameters
    ----------
    result : jigsolve.api.Result
        With at least one placed puzzle.
    out : Path
        An existing folder.
    images : dict of str to ndarray
        Source -> RGB image of every input.

    Returns
    -------
    list of str
        The names written.
    """
    from ..assemble import draw_assembly_map, render_assembled, render_clusters
    from ..assemble.pose import grid_pitch

    pieces = list(result.solution.pieces)
    by_id = {p.id: p for p in pieces}
    puzzles = list(result.solution.puzzles)
    pitches = [grid_pitch([by_id[pl.piece] for pl in pz.placements]) for pz in puzzles]
    write_image(out / "solution.png", render_clusters(by_id, puzzles, images, pitches))
    names = ["solution.png"]
    mixed = len(result.solution.stats.get("assembly", {}).get("puzzles") or ())
    for k in range(mixed if mixed > 1 else 0):   # several puzzles by their frames: each its own picture too
        pz = puzzles[k]
        name = f"solution_puzzle_{k + 1}.png"
        write_image(out / name, render_assembled(by_id, list(pz.placements), images, pz.rows, pz.cols, pitches[k]))
        names.append(name)
    # Several puzzles: each label says which, numbered as on solution.png, each puzzle's outlines in its colour.
    where = {pl.piece: (k, pl) for k, pz in enumerate(puzzles) for pl in pz.placements}
    for i, src in enumerate(result.sources):
        labels = []
        for p in pieces:
            if p.source == src and p.id in where:
                k, pl = where[p.id]
                head = f"{k + 1}: " if len(puzzles) > 1 else ""
                text = f"{head}r{pl.row} c{pl.col}\nturn {round(pl.rotation_deg) % 360}"
                labels.append((p, text, PUZZLE_COLOURS[k % len(PUZZLE_COLOURS)]) if mixed > 1 else (p, text))
        name = output_name("assembly_map", i, src)
        write_image(out / name, draw_assembly_map(images[src], labels))
        names.append(name)
    return names


def save_solve(result, out: str | Path, force: bool = False) -> list[str]:
    """Write every output of :func:`jigsolve.solve` into ``out``, replacing earlier ones only with ``force``.

    Parameters
    ----------
    result : jigsolve.api.Result
    out : str or Path
    force : bool
        Replace earlier results.

    Returns
    -------
    list of str
        The names written.

    Raises
    ------
    OutputError
        The folder cannot take the outputs (see :func:`check_folder`) or cannot be written.
    """
    check_folder(out, force, is_solve_output)
    with staged_folder(out, is_solve_output) as stage:
        return write_solve(result, stage)


def save_inspect(vision, out: str | Path, force: bool = False) -> None:
    """pieces.json and one overlay per scan of :func:`jigsolve.inspect`'s result into ``out``.

    Parameters
    ----------
    vision : jigsolve.vision.VisionResult
    out : str or Path
    force : bool
        Replace earlier results.

    Raises
    ------
    OutputError
    """
    from ..model import write_solution

    check_folder(out, force, is_inspect_output)
    with staged_folder(out, is_inspect_output) as stage:
        write_solution(vision.solution, stage / "pieces.json")
        write_overlays(vision, stage)
