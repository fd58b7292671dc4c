"""The public API: :func:`inspect`, :func:`match` and :func:`solve`, each one call from scans to an answer.

The command line is a thin layer over these three (as black's over
``format_str``): it parses arguments, calls them, writes the outputs with
:mod:`jigsolve.outputs` and sets the exit code.  Nothing here prints, names
a command-line option or writes a file.

Example
-------
>>> import jigsolve
>>> result = jigsolve.solve(["scans/"])                       # doctest: +SKIP
>>> pz = result.solution.puzzles[0]                           # doctest: +SKIP
>>> print(pz.rows, pz.cols, result.complete)                  # doctest: +SKIP
>>> jigsolve.outputs.save_solve(result, "solved")             # doctest: +SKIP
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

from .model import Piece, Solution

__all__ = ["InputError", "SolveConfig", "Result", "inspect", "match", "solve", "make_verifier"]

Progress = Callable[[str, int, int], None]   # (stage, done, total)

MIN_PIECES = 2               # fewer found: nothing to assemble (a 1 x 2 strip has two)
MAX_CELLS_PER_PIECE = 4      # a grid given by rows and cols: at most this many cells for each piece found


class InputError(ValueError):
    """The input cannot be used (no image could be read, too few pieces, a grid that cannot fit): one line."""


@dataclass(frozen=True)
class SolveConfig:
    """Everything :func:`solve` can be told, in two parts.

    Parameters
    ----------
    vision : jigsolve.vision.VisionConfig
        Segmentation, breakpoints, sides (Burdea & Wolfson, II-B 1-6).
    assembly : jigsolve.assemble.AssemblyConfig
        Matching (II-B 7), frame and interior (II-C).
    """

    vision: Any = None
    assembly: Any = None

    def __post_init__(self) -> None:
        from .assemble import AssemblyConfig
        from .vision import VisionConfig

        if self.vision is None:
            object.__setattr__(self, "vision", VisionConfig())
        if self.assembly is None:
            object.__setattr__(self, "assembly", AssemblyConfig())
        if not isinstance(self.vision, VisionConfig) or not isinstance(self.assembly, AssemblyConfig):
            raise ValueError("SolveConfig takes a VisionConfig and an AssemblyConfig")


@dataclass(frozen=True, eq=False)
class Result:
    """What :func:`solve` found.

    Attributes
    ----------
    solution : Solution
        The puzzles with their placements, the pieces (as the assembly left them: breakpoints it moved are
        moved), ``unplaced`` and ``rejected`` with their reasons, and ``stats``.
    complete : bool
        Every cell of the grid filled and no piece left over.
    sources : tuple of str
        The images read, in order.
    vision : jigsolve.vision.VisionResult
        The vision stage's own result (pieces as found, rejected blobs), for overlays.
    frame_cycle : tuple of int or None
        The frame pieces in cycle order (the paper's ATSP tour); None when frame and interior were filled
        together.
    messages, warnings, errors : tuple of str
        The assembly's messages, the vision stage's warnings, the inputs that could not be read.
    timings : dict
        Seconds per stage: vision, match, frame, interior, pose.
    """

    solution: Solution
    complete: bool
    sources: tuple[str, ...]
    vision: object
    frame_cycle: tuple[int, ...] | None = None
    messages: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    errors: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict)

    @property
    def pieces(self) -> tuple[Piece, ...]:
        """The pieces, as placed."""
        return self.solution.pieces


def _sources(inputs: Any) -> tuple[list[str], list[str], list[str]]:
    """The input images, the errors and the images left out of folders (:func:`collect_inputs`)."""
    from .vision.pipeline import collect_inputs, skipped_in_folders

    given = [os.fspath(inputs)] if isinstance(inputs, (str, os.PathLike)) else [os.fspath(i) for i in inputs]
    return (*collect_inputs(given), skipped_in_folders(given))


def inspect(inputs: Sequence[str] | str, *, back: bool = False, config=None, workers: int = 1,
            progress: Progress | None = None, dask_address=None):
    """Find the pieces in scans: outlines, breakpoints, sides (Burdea & Wolfson, II-B 1-6).

    Parameters
    ----------
    inputs : str or sequence of str
        Image files (png, jpg, tiff, bmp) or folders of them.
    back : bool
        The scans show the pieces' backs (mirror images).
    config : jigsolve.vision.VisionConfig, optional
    workers : int
        Processes segmenting images in parallel; the result is the same.
    progress : callable, optional
        Called as ``progress(stage, done, total)``.
    dask_address : str or distributed.Client, optional
        A dask.distributed scheduler to segment the images on (they are sent to it); the result is the same.

    Returns
    -------
    jigsolve.vision.VisionResult
        ``solution`` (pieces and rejected blobs), ``errors`` (one line per input that could not be read),
        ``warnings``, ``sources``.

    Raises
    ------
    InputError
        When no input image can be read, naming each.
    """
    from .vision import VisionConfig, extract_pieces

    cfg = replace(config or VisionConfig(), back=back) if back else (config or VisionConfig())
    sources, errors, skipped = _sources(inputs)
    if not sources:
        raise InputError("; ".join(errors + skipped) if errors or skipped else "no input images")
    found = extract_pieces(sources, cfg, progress=progress, workers=workers, dask_address=dask_address)
    result = replace(found, errors=errors + found.errors, warnings=skipped + found.warnings)
    if not result.sources:
        raise InputError("no input image could be read: " + "; ".join(result.errors))
    return result


def match(pieces: Sequence[Piece], *, config=None, workers: int = 1, dask_address=None,
          progress: Progress | None = None):
    """Score every compatible pair of sides by least squares (Burdea & Wolfson, II-B 7).

    Parameters
    ----------
    pieces : sequence of Piece
        From :func:`inspect` (``result.solution.pieces``) or a ``pieces.json``.
    config : jigsolve.match.MatchConfig, optional
    workers : int
        Threads scoring blocks of pairs.
    dask_address : str or distributed.Client, optional
        A dask.distributed scheduler to run the blocks on.
    progress : callable, optional
        Called as ``progress("matching", done, total)``.

    Returns
    -------
    jigsolve.match.Candidates
        Each side's best candidates with their scores and rigid motions.
    """
    from .match import MatchConfig, all_pairs

    cb = (lambda d, n: progress("matching", d, n)) if progress else None
    return all_pairs(list(pieces), config or MatchConfig(), workers=workers, dask_address=dask_address,
                     progress=cb)


def solve(inputs: Sequence[str] | str, *, rows: int | None = None, cols: int | None = None, back: bool = False,
          puzzles: int | None = None, grids: Sequence[tuple[int, int]] = (), config: SolveConfig | None = None,
          workers: int = 1, progress: Progress | None = None, verify: Any = None, rounds: int = 6,
          dask_address=None) -> Result:
    """The main job: from scans of the loose pieces to the assembled puzzle (Burdea & Wolfson, Fig. 1).

    Parameters
    ----------
    inputs : str or sequence of str
        Image files or folders of them.
    rows, cols : int, optional
        The grid, when pieces are missing or the frame cannot tell it; both or neither.
    back : bool
        The scans show the pieces' backs.
    puzzles : int, optional
        How many puzzles the pieces are mixed from; None: one, unless the frame pieces close several frames
        (more than four corners), each then a puzzle of ``solution.puzzles``.
    grids : sequence of (int, int), optional
        Several puzzles mixed, each one's grid (rows, cols): a puzzle whose frame pieces are missing is filled
        from the pieces the others leave over.
    config : SolveConfig, optional
    workers : int
        Processes and threads.
    progress : callable, optional
        Called as ``progress(stage, done, total)``.
    verify : Verifier or callable, optional
        Run the verification loop of Fig. 1 with this verifier (a :class:`jigsolve.verify.Verifier`, or a
        function of the pieces found that makes one, as :func:`make_verifier` does): the global solution's
        matings verified, the score matrix updated, solved again; each round in ``stats["verification"]``.
    rounds : int
        The loop's rounds at most.
    dask_address : str or distributed.Client, optional
        A dask.distributed scheduler (``"tcp://host:8786"``): each image is segmented and every block of
        pairs of sides scored on its workers; the result is the same.

    Returns
    -------
    Result

    Raises
    ------
    InputError
        No readable image, fewer than 4 pieces, a grid with far more cells than pieces, a number of
        puzzles that the frames found do not fit, or a verifier that cannot be made for these pieces.
    """
    from .assemble import PuzzleCountError, assemble

    cfg = config or SolveConfig()
    asm_cfg = _assembly_config(cfg.assembly, rows, cols, puzzles, grids)   # bad arguments refused before vision
    t0 = time.perf_counter()
    vis = inspect(inputs, back=back, config=cfg.vision, workers=workers, progress=progress,
                  dask_address=dask_address)
    t_vision = time.perf_counter() - t0
    pieces = list(vis.solution.pieces)
    if len(pieces) < MIN_PIECES:
        unread = f" ({len(vis.errors)} inputs could not be read: {'; '.join(vis.errors)})" if vis.errors else ""
        raise InputError(f"only {len(pieces)} pieces found in the input{unread}; nothing to assemble")
    kinds = {s.kind for p in pieces for s in p.sides}
    if not {"tab", "blank"} <= kinds:
        raise InputError(f"the {len(pieces)} pieces found have no {'tab' if 'blank' in kinds else 'blank'} "
                         "side: nothing mates, nothing to assemble")
    if rows is not None and rows * cols > MAX_CELLS_PER_PIECE * len(pieces):
        raise InputError(f"a {rows} x {cols} grid has {rows * cols} cells for the {len(pieces)} pieces found "
                         f"(at most {MAX_CELLS_PER_PIECE} cells a piece): check the grid")
    cb = (lambda d, n: progress("interior (beam search)", d, n)) if progress else None
    try:
        if verify is None:
            asm = assemble(pieces, asm_cfg, workers=workers, rejected=vis.solution.rejected,
                           stats=vis.solution.stats, progress=cb, dask_address=dask_address)
        else:
            asm = _verified(pieces, verify, asm_cfg, rounds, workers, vis, progress)
    except PuzzleCountError as e:
        raise InputError(str(e)) from None
    timings = {"vision": round(t_vision, 3), **{k: round(v, 3) for k, v in asm.timings.items()}}
    asm.solution.stats.setdefault("assembly", {})["timings"] = timings
    return Result(solution=asm.solution, complete=asm.complete, sources=tuple(vis.sources), vision=vis,
                  frame_cycle=tuple(asm.frame.cycle) if asm.frame else None, messages=tuple(asm.messages),
                  warnings=tuple(vis.warnings), errors=tuple(vis.errors), timings=timings)


def _assembly_config(base, rows, cols, puzzles, grids):
    """The AssemblyConfig of :func:`solve`'s grid arguments; InputError when they cannot go together."""
    if (rows is None) != (cols is None):
        raise InputError("give both rows and cols, or neither")
    if puzzles is not None and (isinstance(puzzles, bool) or not isinstance(puzzles, int) or puzzles < 1):
        raise InputError(f"the number of puzzles must be a whole number of at least 1, got {puzzles!r}")
    if puzzles is not None and puzzles > 1 and rows is not None:
        raise InputError("a grid (rows and cols) is one puzzle's: give it or several puzzles, not both")
    grids = tuple((int(r), int(c)) for r, c in grids)
    if grids and (rows is not None or (puzzles is not None and puzzles != len(grids))):
        raise InputError(f"{len(grids)} grids given: give no rows and cols, and no other number of puzzles")
    asm_cfg = replace(base, rows=rows, cols=cols) if rows is not None else base
    asm_cfg = replace(asm_cfg, puzzles=puzzles) if puzzles is not None else asm_cfg
    asm_cfg = replace(asm_cfg, grids=grids, puzzles=len(grids)) if len(grids) > 1 else asm_cfg
    if len(grids) == 1:
        asm_cfg = replace(asm_cfg, rows=grids[0][0], cols=grids[0][1])
    return asm_cfg


def _verified(pieces: list, verify: Any, cfg, rounds: int, workers: int, vis, progress):
    """The verification loop (Fig. 1) as the assembly: its last round's, with every round in the stats."""
    from .verify import LoopConfig, verification_loop

    try:
        verifier = verify if hasattr(verify, "verify") else verify(pieces)
    except ValueError as e:
        raise InputError(str(e)) from None
    cb = (lambda k, d, n: progress(f"verifying round {k}", d, n)) if progress else None
    t0 = time.perf_counter()
    loop = verification_loop(pieces, verifier, cfg, LoopConfig(max_rounds=rounds), workers=workers, progress=cb,
                             rejected=vis.solution.rejected, stats=vis.solution.stats)
    asm: Any = loop.assembly
    asm.timings["verification loop"] = time.perf_counter() - t0   # every round: matching, solving, verifying
    asm.solution.stats["verification"] = [
        {**{k: v for k, v in r.__dict__.items() if k != "checked"},
         "checked": [{"a": [a, sa], "b": [b, sb], "verdict": v} for a, sa, b, sb, v in r.checked]}
        for r in loop.rounds]
    return asm


def make_verifier(spec: str, ask_folder: str | None = None) -> Callable[[list], Any]:
    """The verifier a spec names, as a function of the pieces found (for :func:`solve`'s ``verify``).

    Parameters
    ----------
    spec : str
        ``robot`` (the simulated force-guided robot, on the scanned outlines, each piece put in between all
        its placed neighbours at once: :class:`jigsolve.robot.verifier.ClosedChainVerifier`; needs the robot
        extra),
        ``truth:FILE`` (the oracle of a ground-truth JSON, for benchmarks) or ``ask`` (a person answers, from
        an image of each mating written into ``ask_folder``).
    ask_folder : str, optional
        Where ``ask`` writes its images.

    Returns
    -------
    callable
        pieces -> Verifier; it raises ValueError when the verifier cannot be made for them.

    Raises
    ------
    InputError
        An unknown spec, an unreadable truth file, or the robot without MuJoCo.
    """
    from pathlib import Path

    from .verify import AskVerifier, oracle_from_truth

    if spec == "robot":
        try:
            from .robot.verifier import ClosedChainVerifier
        except ImportError as e:
            raise InputError(f"the robot verifier needs MuJoCo ({e}): pip install 'jigsolve[robot]'") from None
        return lambda pieces: ClosedChainVerifier({p.id: p.outline for p in pieces if p.outline is not None})
    if spec == "ask":
        folder = ask_folder or "."
        return lambda pieces: AskVerifier({p.id: p.outline for p in pieces if p.outline is not None}, folder)
    if spec.startswith("truth:"):
        from .model import read_solution

        path = Path(spec[len("truth:"):])
        try:
            truth = read_solution(path)
        except ValueError as e:
            raise InputError(str(e)) from None
        if not truth.puzzles:
            raise InputError(f"{path}: the ground truth holds no puzzle")
        return lambda pieces: oracle_from_truth(pieces, truth, truth_dir=path.parent)
    raise InputError(f"unknown verifier {spec!r}: robot, ask or truth:GROUND_TRUTH.json")
