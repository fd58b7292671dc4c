"""The ``jigsolve`` command: a thin layer over the library.

Exit codes: 0 success, 1 a partial result, 2 unusable input or bad arguments
(always with a one-line message naming what is wrong).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
import re
import sys
from pathlib import Path
from urllib.parse import quote

from . import __version__


class UsageError(Exception):
    """Bad arguments or unusable input: reported in one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line instead of argparse's usage block
        message = re.sub(r"^argument ([^:/ ]+)(/[^: ]+)?: ", r"\1 ", message)
        raise UsageError(f"{self.prog}: {message}")


# ----------------------------------------------------- argument types -----
# Every numeric option is checked when it is parsed: finite and in range, or refused by name.

def _shown(text: str) -> str:
    """An option's value as the user typed it, quoted when it holds spaces or control characters."""
    text = text[:40]
    return text if text.isprintable() and text.strip() == text and text else repr(text)


def int_in(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            v = int(text.strip(), 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {_shown(text)}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be between {lo} and {hi}, got {_shown(text)}")
        return v
    return parse


def float_in(lo: float, hi: float, lo_open: bool = False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {_shown(text)}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {_shown(text)}")
        if v < lo or v > hi or (lo_open and v == lo):
            span = f"over {lo:g} and at most {hi:g}" if lo_open else f"between {lo:g} and {hi:g}"
            raise argparse.ArgumentTypeError(f"must be {span}, got {_shown(text)}")
        return v
    return parse


SEED = int_in(0, 2 ** 32 - 1)
WORKERS = int_in(1, 256)
MAX_GRID = 1000              # rows or columns of a puzzle to solve
MAX_GENERATED_PIECES = 20_000
MAX_SHEET_PIXELS = 80_000_000   # a rendered sheet holds 12 bytes a pixel in floats, plus its copies
DEFAULT_MAX_MEGAPIXELS = 150.0
MAX_CELLS_PER_PIECE = 4      # a grid given with --rows/--cols: at most this many cells for each piece found


# ------------------------------------------------------------ generate -----

def _workers(n: int | None) -> int:
    """Worker processes: all cores by default."""
    if n is None:
        return os.cpu_count() or 1
    if n < 1:
        raise UsageError(f"--workers must be at least 1, got {n}")
    return n


GENERATED = ("ground_truth.json", "cut.svg")


def _is_generated(path: Path) -> bool:
    return path.name in GENERATED or (path.name.startswith("scan_") and path.suffix == ".png")


def prepare_output_dir(out: Path, force: bool) -> None:
    prepare_folder(out, force, _is_generated)


def _progress(label: str):
    """A rich progress bar on stderr; returns (callback, context manager)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    prog = Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=Console(stderr=True), transient=False)
    task = prog.add_task(label, total=None)

    def update(done: int, total: int) -> None:
        prog.update(task, completed=done, total=total)

    return update, prog


def synth_config_from_args(args: argparse.Namespace):
    from .synth import CutConfig, ScanConfig, SynthConfig

    try:
        return SynthConfig(
            cut=CutConfig(rows=args.rows, cols=args.cols, similar=args.similar),
            scan=ScanConfig(px=args.px, per_sheet=args.per_sheet, background=args.background, picture=args.picture,
                            back=args.back, noise=args.noise),
            puzzles=args.puzzles,
            seed=args.seed,
            cell_mm=args.cell_mm,
        )
    except ValueError as e:
        raise UsageError(f"jigsolve generate: {e}") from None


def run_generate(config, out: Path, force: bool, quiet: bool = False, workers: int = 1) -> dict:
    from .files import staged_folder
    from .synth import describe, make_synth

    prepare_output_dir(out, force)
    n = config.cut.rows * config.cut.cols * config.puzzles
    if n > MAX_GENERATED_PIECES:
        raise UsageError(f"jigsolve generate: {n} pieces asked for; at most {MAX_GENERATED_PIECES} (fewer --rows, "
                         "--cols or --puzzles)")
    synth = make_synth(config)
    big = max(synth.sheets, key=lambda sh: sh.size[0] * sh.size[1])
    if big.size[0] * big.size[1] > MAX_SHEET_PIXELS:
        raise UsageError(f"jigsolve generate: a sheet of {big.size[0]} x {big.size[1]} pixels would be rendered; at "
                         f"most {MAX_SHEET_PIXELS / 1e6:.0f} megapixels (fewer --per-sheet or a smaller --px)")
    with staged_folder(out, _is_generated) as stage:
        if quiet:
            synth.write(stage, workers=workers)
        else:
            update, prog = _progress("scanning sheets")
            with prog:
                synth.write(stage, progress=update, workers=workers)
    info = describe(synth)
    info["out"] = str(out)
    return info


def cmd_generate(args: argparse.Namespace) -> int:
    info = run_generate(synth_config_from_args(args), Path(args.out), args.force, args.quiet, _workers(args.workers))
    print(f"wrote {info['pieces']} pieces ({info['corner']} corner, {info['edge']} edge, {info['interior']} interior) "
          f"of {info['puzzles']} puzzle(s) on {info['sheets']} scans to {info['out']}/, "
          f"with ground_truth.json and cut.svg")
    return 0


# --------------------------------------------------------------- score -----

def cmd_score(args: argparse.Namespace) -> int:
    from .model import read_solution
    from .score import format_score, score

    try:
        sol = read_solution(args.solution)
        truth = read_solution(args.truth)
    except ValueError as e:
        raise UsageError(f"jigsolve score: {e}") from None
    if not truth.puzzles:
        raise UsageError(f"jigsolve score: {args.truth} holds no puzzle to score against")
    sc = score(sol, truth, allow_mirror=args.allow_mirror, solution_dir=None, truth_dir=Path(args.truth).parent)
    if args.json:
        print(json.dumps(sc.as_dict()))
    else:
        print(format_score(sc))
    return 0


# ------------------------------------------------------------- inspect -----

INSPECT_OUTPUTS = ("pieces.json",)


def _is_inspect_output(path: Path) -> bool:
    return path.name in INSPECT_OUTPUTS or (path.name.startswith("overlay_") and path.suffix == ".png")


def prepare_folder(out: Path, force: bool, is_ours) -> None:
    """Check that ``out`` can take our outputs without losing anything unasked; touch nothing.

    A folder holding only earlier outputs of the same command may be replaced
    with ``force`` (the replacing is done by :func:`jigsolve.files.staged_folder`
    once the new outputs are complete); a folder with anything else in it is
    never touched.
    """
    from .files import is_staging

    if out.exists() and not out.is_dir():
        raise UsageError(f"output folder {out} is a file")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise UsageError(f"output folder {out}: {parent} is a file, not a folder")
            break
    if not out.exists():
        return
    try:
        entries = [p for p in out.iterdir() if not is_staging(p)]
    except OSError as e:
        raise UsageError(f"output folder {out}: {e.strerror or e}") from None
    foreign = [p for p in entries if not is_ours(p)]
    if foreign:
        raise UsageError(f"output folder {out} holds other files (e.g. {foreign[0].name}); choose an empty folder")
    if entries and not force:
        raise UsageError(f"output folder {out} already holds earlier results; pass --force to replace them")


def vision_config_from_args(args: argparse.Namespace):
    from dataclasses import replace

    from .vision import SideConfig, VisionConfig

    try:
        if not args.scale_tolerance >= 0:
            raise ValueError(f"--scale-tolerance must be 0 or more, got {args.scale_tolerance}")
        return VisionConfig(smoothing=args.smoothing, back=args.back, sides=replace(SideConfig(), samples=args.samples),
                            scale_tolerance=args.scale_tolerance, max_pixels=int(args.max_pixels * 1e6))
    except ValueError as e:
        raise UsageError(f"jigsolve: {e}") from None


def run_vision(inputs: list[str], cfg, quiet: bool, workers: int = 1):
    """Collect the inputs and run the vision stage with a progress bar; (result, input errors)."""
    from .vision import collect_inputs, extract_pieces

    sources, errors = collect_inputs(inputs)
    if not sources:
        raise UsageError("; ".join(errors) if errors else "no input images")
    if quiet:
        result = extract_pieces(sources, cfg, workers=workers)
    else:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=Console(stderr=True)) as prog:
            tasks: dict[str, int] = {}

            def update(stage: str, done: int, total: int) -> None:
                if stage not in tasks:
                    tasks[stage] = prog.add_task(stage, total=total)
                prog.update(tasks[stage], completed=done)

            result = extract_pieces(sources, cfg, progress=update, workers=workers)
    for line in result.warnings:   # an image with no pieces, photos at another scale...
        print(f"warning: {line}", file=sys.stderr)
    if not result.sources:
        raise UsageError("no input image could be read: " + "; ".join(errors + result.errors))
    return result, errors + result.errors


def write_overlays(result, out: Path, images: dict | None = None, pieces: list | None = None) -> list[Path]:
    """One overlay PNG per input image; ``images`` (source -> RGB) saves reading them again; ``pieces``
    (default: the vision stage's) are drawn instead, e.g. as the assembly left them (breakpoints mended)."""
    from .vision import draw_overlay, read_image

    drawn = list(result.solution.pieces) if pieces is None else list(pieces)
    paths = []
    for i, src in enumerate(result.sources):
        pieces = [p for p in drawn if p.source == src]
        rejected = [r for r in result.solution.rejected if r["source"] == src]
        rgb = images[src] if images is not None else read_image(src)
        img = draw_overlay(rgb, pieces, rejected)
        path = out / output_name("overlay", i, src)
        cv2_write(path, img)
        paths.append(path)
    return paths


def output_name(kind: str, index: int, source: str) -> str:
    """The name of an output made from one input image: its kind, number and a safe short form of its name."""
    from .files import safe_stem

    return f"{kind}_{index + 1:03d}_{safe_stem(Path(source).name)}.png"


def cv2_write(path: Path, rgb) -> None:
    from .files import write_image

    write_image(path, rgb)


def cmd_inspect(args: argparse.Namespace) -> int:
    from .files import staged_folder
    from .model import write_solution

    out = Path(args.out)
    prepare_folder(out, args.force, _is_inspect_output)
    cfg = vision_config_from_args(args)
    result, errors = run_vision(args.inputs, cfg, args.quiet, _workers(args.workers))
    for line in errors:
        print(f"error: {line}", file=sys.stderr)
    with staged_folder(out, _is_inspect_output) as stage:
        write_solution(result.solution, stage / "pieces.json")
        write_overlays(result, stage)
    sol = result.solution
    kinds = [p.kind for p in sol.pieces]
    print(f"{len(sol.pieces)} pieces ({kinds.count('corner')} corner, {kinds.count('edge')} edge, "
          f"{kinds.count('interior')} interior) in {len(result.sources)} images; {len(sol.rejected)} blobs rejected")
    reasons: dict[str, int] = {}
    for r in sol.rejected:
        key = r["reason"].split(" (")[0]
        reasons[key] = reasons.get(key, 0) + 1
    for reason, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
        print(f"  rejected {n}: {reason}")
    print(f"wrote {out}/pieces.json and {len(result.sources)} overlays")
    return 1 if errors else 0


# --------------------------------------------------------------- match -----

def _is_match_output(path: Path) -> bool:
    return path.name in ("pieces.json", "candidates.json")


def cmd_match(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .files import staged_folder, write_text_atomic
    from .match import MatchConfig, PictureConfig, all_pairs, candidates_to_dict
    from .model import read_solution, write_solution

    out = Path(args.out)
    prepare_folder(out, args.force, _is_match_output)
    errors: list[str] = []
    if len(args.inputs) == 1 and args.inputs[0].endswith(".json"):
        try:
            pieces = list(read_solution(args.inputs[0]).pieces)
        except ValueError as e:
            raise UsageError(f"jigsolve match: {e}") from None
        sol = None
    else:
        result, errors = run_vision(args.inputs, vision_config_from_args(args), args.quiet, _workers(args.workers))
        for line in errors:
            print(f"error: {line}", file=sys.stderr)
        sol = result.solution
        pieces = list(sol.pieces)
    try:
        cfg = replace(MatchConfig(), slack=args.slack, top_k=args.top_k or MatchConfig().top_k,
                      picture=replace(PictureConfig(), mode=args.picture))
        cand = all_pairs(pieces, cfg, workers=_workers(args.workers), dask_address=args.dask)
    except ValueError as e:
        raise UsageError(f"jigsolve match: {e}") from None
    same_input = sol is None and Path(args.inputs[0]).resolve() == (out / "pieces.json").resolve()
    keep = ("pieces.json",) if same_input else ()
    with staged_folder(out, _is_match_output, keep=keep) as stage:   # the input pieces.json is never lost
        if sol is not None:
            write_solution(sol, stage / "pieces.json")
        write_text_atomic(stage / "candidates.json", json.dumps(candidates_to_dict(cand), separators=(",", ":")) + "\n")
    either = int(cand.table.either.sum())
    print(f"{len(pieces)} pieces, {len(cand.table)} tab and blank sides"
          f"{f' ({either} bulging both ways, matched as either kind)' if either else ''}: {cand.pairs_scored} of "
          f"{cand.pairs_total} tab x blank pairs scored after the pre-filters, {len(cand.tab)} candidates kept "
          f"(top {cfg.top_k} per side); picture cue {'used' if cand.picture.get('used') else 'not used'}"
          f"{'' if cand.picture.get('used') else ' (' + str(cand.picture.get('reason', '')) + ')'}; "
          f"wrote {out}/candidates.json")
    return 1 if errors else 0


def _add_picture_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--picture", default="auto", choices=("auto", "on", "off"),
                   help="add the colour difference across each pair of sides (read from the scans just inside "
                   "the pieces) to its shape score, for pieces whose fronts show a picture; auto: when the "
                   "colours tell the matings the shapes are surest of from the rest, never for backs (default: "
                   "%(default)s)")


# --------------------------------------------------------------- solve -----

SOLVE_OUTPUTS = ("solution.json", "solution.png", "report.html", "pieces.json")


def _is_solve_output(path: Path) -> bool:
    return path.name in SOLVE_OUTPUTS or (path.suffix == ".png" and path.name.startswith(("assembly_map", "overlay_")))


def run_solve(inputs: list[str], out: Path, vision_cfg, rows, cols, workers: int, quiet: bool, kbest: int = 200,
              loop_closure: str = "auto", picture: str = "auto"):
    """The main job: vision, matching, frame, interior, poses; writes every output. Returns (assembly, errors)."""
    import time as _time
    from dataclasses import replace

    from .assemble import AssemblyConfig, assemble
    from .assemble.interior import BeamConfig
    from .files import staged_folder
    from .match import MatchConfig, PictureConfig

    t0 = _time.perf_counter()
    result, errors = run_vision(inputs, vision_cfg, quiet, workers)
    t_vision = _time.perf_counter() - t0
    pieces = list(result.solution.pieces)
    if len(pieces) < 4:
        unread = f" ({len(errors)} inputs could not be read: {'; '.join(errors)})" if errors else ""
        raise UsageError(f"jigsolve solve: only {len(pieces)} pieces found in the input{unread}; nothing to assemble")
    if rows is not None and rows * cols > MAX_CELLS_PER_PIECE * len(pieces):
        raise UsageError(f"jigsolve solve: a {rows} x {cols} grid has {rows * cols} cells for the {len(pieces)} "
                         f"pieces found; check --rows and --cols (at most {MAX_CELLS_PER_PIECE} cells a piece)")
    cfg = AssemblyConfig(rows=rows, cols=cols, beam=replace(BeamConfig(), kbest=kbest), loop_closure=loop_closure,
                         match=replace(MatchConfig(), picture=replace(PictureConfig(), mode=picture)))
    if quiet:
        asm = assemble(pieces, cfg, workers=workers, rejected=result.solution.rejected, stats=result.solution.stats)
    else:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=Console(stderr=True)) as prog:
            task = prog.add_task("interior (beam search)", total=None)
            asm = assemble(pieces, cfg, workers=workers, rejected=result.solution.rejected,
                           stats=result.solution.stats,
                           progress=lambda d, n: prog.update(task, completed=d, total=n))
    t0 = _time.perf_counter()
    with staged_folder(out, _is_solve_output) as stage:
        timings = write_solve_outputs(stage, result, asm, errors, t_vision, t0)
    return asm, errors, timings


def write_solve_outputs(out: Path, result, asm, errors: list[str], t_vision: float, t0: float) -> dict:
    """solution.json, solution.png, the assembly maps, the overlays and report.html into ``out``; the timings."""
    import html
    import time as _time

    from .assemble import draw_assembly_map, render_assembled
    from .assemble.pose import grid_pitch
    from .model import write_solution
    from .files import write_text_atomic
    from .vision import read_image

    sol = asm.solution
    timings = {"vision": round(t_vision, 3), **{k: round(v, 3) for k, v in asm.timings.items()}}
    sol.stats.setdefault("assembly", {})["timings"] = timings
    write_solution(sol, out / "solution.json")
    pieces = list(sol.pieces)   # as the assembly left them (breakpoints may have been mended)
    by_id = {p.id: p for p in pieces}
    images = {src: read_image(src) for src in result.sources}
    outputs = ["solution.json"]
    if sol.puzzles:
        pz = sol.puzzles[0]
        pic = render_assembled(by_id, list(pz.placements), images, pz.rows, pz.cols, grid_pitch(pieces))
        cv2_write(out / "solution.png", pic)
        outputs.append("solution.png")
        where = {pl.piece: pl for pl in pz.placements}
        for i, src in enumerate(result.sources):
            labels = [(p, f"r{where[p.id].row} c{where[p.id].col}\nturn {round(where[p.id].rotation_deg) % 360}")
                      for p in pieces if p.source == src and p.id in where]
            name = output_name("assembly_map", i, src)
            cv2_write(out / name, draw_assembly_map(images[src], labels))
            outputs.append(name)
    overlays = write_overlays(result, out, images, pieces)   # the pieces as solved: mended breakpoints shown
    timings["write"] = round(_time.perf_counter() - t0, 3)
    # One page with inputs, overlays, the frame cycle, score statistics and timings.
    info = sol.stats.get("assembly", {})
    rows_html = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>" for k, v in info.items()
                        if k != "timings")
    page = ["<!doctype html><meta charset='utf-8'><title>jigsolve report</title>",
            "<style>body{font-family:sans-serif;margin:2em} img{max-width:100%;border:1px solid #ccc} "
            "td{padding:2px 8px}</style>",
            "<h1>jigsolve report</h1>",
            f"<p>{len(pieces)} pieces from {len(result.sources)} images; {len(sol.rejected)} blobs rejected; "
            f"{len(sol.unplaced)} pieces unplaced; {'complete' if asm.complete else 'partial'} solution.</p>",
            "<h2>Solution</h2><img src='solution.png'>" if "solution.png" in outputs else "",
            "<h2>Frame cycle</h2><p>" + (" &rarr; ".join(str(p) for p in asm.frame.cycle) if asm.frame else "none: pieces missing from the frame, so frame and interior were filled together")
            + "</p>",
            "<h2>Statistics</h2><table>" + rows_html + "</table>",
            "<h2>Timings (s)</h2><table>" + "".join(f"<tr><td>{k}</td><td>{v}</td></tr>" for k, v in timings.items())
            + "</table>",
            "<h2>Messages</h2><ul>" + "".join(f"<li>{html.escape(m)}</li>"
                                              for m in result.warnings + asm.messages + errors) + "</ul>",
            "<h2>Inputs</h2><ul>" + "".join(f"<li>{html.escape(s)}</li>" for s in result.sources) + "</ul>",
            "<h2>Assembly maps</h2>" + "".join(f"<img src='{quote(n)}'>" for n in outputs
                                               if n.startswith("assembly_map")),
            "<h2>Overlays</h2>" + "".join(f"<img src='{quote(p.name)}'>" for p in overlays)]
    write_text_atomic(out / "report.html", "\n".join(page) + "\n")
    return timings


def cmd_solve(args: argparse.Namespace) -> int:
    if (args.rows is None) != (args.cols is None):
        raise UsageError("give both --rows and --cols, or neither")
    for name in ("rows", "cols"):
        if getattr(args, name) is not None and getattr(args, name) < 2:
            raise UsageError(f"--{name} must be at least 2, got {getattr(args, name)}")
    if args.kbest < 1:
        raise UsageError(f"--kbest must be at least 1, got {args.kbest}")
    out = Path(args.out)
    prepare_folder(out, args.force, _is_solve_output)
    asm, errors, timings = run_solve(args.inputs, out, vision_config_from_args(args), args.rows, args.cols,
                                     _workers(args.workers), args.quiet, args.kbest, args.loop_closure,
                                     args.picture)
    for line in errors:
        print(f"error: {line}", file=sys.stderr)
    sol = asm.solution
    if sol.puzzles:
        pz = sol.puzzles[0]
        print(f"placed {len(pz.placements)} of {len(sol.pieces)} pieces in a {pz.rows} x {pz.cols} grid "
              f"({'complete' if asm.complete else 'partial'}); timings {timings}")
    pic = sol.stats.get("assembly", {}).get("picture", {})
    if pic.get("used"):
        print(f"the picture cue was used: the surest matings differ in colour {pic['confident_colour_ratio']:.2f} "
              "times as much as a typical pair (--picture off matches shapes alone)")
    for m in asm.messages:
        print(f"warning: {m}", file=sys.stderr)
    if sol.unplaced:
        print(f"warning: {len(sol.unplaced)} pieces unplaced (see solution.json)", file=sys.stderr)
    print(f"wrote {out}/solution.json, solution.png, assembly maps and report.html")
    return 0 if asm.complete and not errors else 1


# ---------------------------------------------------------------- demo -----

def cmd_demo(args: argparse.Namespace) -> int:
    from .model import read_solution
    from .score import format_score, score
    from .synth import CutConfig, SynthConfig

    out = Path(args.out)
    scans, solved = out / "scans", out / "solved"
    if out.exists() and not out.is_dir():
        raise UsageError(f"output folder {out} is a file")
    workers = _workers(args.workers)
    config = SynthConfig(cut=CutConfig(rows=8, cols=13), seed=args.seed)
    info = run_generate(config, scans, force=True, quiet=args.quiet, workers=workers)
    print(f"demo: generated the paper's 8 x 13 = {info['pieces']}-piece puzzle as {info['sheets']} simulated scans "
          f"in {scans}/ ({info['corner']} corner, {info['edge']} edge, {info['interior']} interior pieces)")
    prepare_folder(solved, True, _is_solve_output)
    from .vision import VisionConfig

    asm, errors, timings = run_solve([str(scans)], solved, VisionConfig(), None, None, workers, args.quiet)
    sc = score(read_solution(solved / "solution.json"), read_solution(scans / "ground_truth.json"),
               truth_dir=scans)
    print(f"demo: solved into {solved}/ (solution.json, solution.png, assembly maps, report.html); timings {timings}")
    print("demo: against the ground truth:")
    print("  " + format_score(sc).replace("\n", "\n  "))
    return 0 if sc.perfect else 1


# --------------------------------------------------------------- robot -----

def _angles(text: str) -> list[float]:
    try:
        angles = [float(a) for a in text.split(",") if a.strip()]
    except ValueError:
        raise UsageError(f"--angles must be comma-separated degrees, got {text!r}") from None
    if not angles or any(not (0 <= a <= 45) for a in angles):   # NaN too
        raise UsageError(f"--angles must be between 0 and 45 degrees, got {text!r}")
    return angles


def cmd_robot_sweep(args: argparse.Namespace) -> int:
    import json

    from .robot.experiments import SweepConfig, rotation_sweep

    angles = _angles(args.angles)
    if args.trials < 1:
        raise UsageError(f"--trials must be at least 1, got {args.trials}")
    cfg = SweepConfig(strategy=args.strategy)
    if args.quiet or args.json:
        res = rotation_sweep(angles, args.trials, cfg, seed=args.seed)
    else:
        update, bar = _progress("mating attempts")
        with bar:
            res = rotation_sweep(angles, args.trials, cfg, seed=args.seed, progress=update)
    if args.json:
        print(json.dumps({f"{a:g}": r["success_rate"] for a, r in res.items()}))
        return 0
    sc = cfg.scene
    print(f"{args.strategy} mating of two {cfg.cell_mm:g} mm pieces, {sc.thickness_mm:g} mm thick, clearance "
          f"{sc.clearance_mm:g} mm; {args.trials} trials per angle, random sign, translation error up to "
          f"{cfg.translation_residual_mm:g} mm")
    for a, r in res.items():
        print(f"  {a:5.2f} deg: success {r['success_rate']:.0%}  {r['verdicts']}"
              + (f"  ({r['unstable']} unstable simulations, no verdict)" if r["unstable"] else ""))
    return 0


def cmd_robot_assemble(args: argparse.Namespace) -> int:
    from .model import read_solution
    from .robot.assembly import assemble_in_simulation, draw_assembly
    from .robot.experiments import SweepConfig

    if args.pieces is not None and args.pieces < 1:
        raise UsageError(f"--pieces must be at least 1, got {args.pieces}")
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise UsageError(f"--out must name a .png file, got {out}")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to replace it")
    if out.is_dir():
        raise UsageError(f"--out {out} is a folder; name a .png file")
    if not out.parent.is_dir():
        raise UsageError(f"--out {out}: the folder {out.parent} does not exist")
    if not os.access(out.parent, os.W_OK):
        raise UsageError(f"--out {out}: the folder {out.parent} is not writable")
    try:
        sol = read_solution(args.solution)
    except (OSError, ValueError) as e:
        raise UsageError(str(e)) from None
    cfg = SweepConfig(strategy=args.strategy, cell_mm=args.cell_mm)
    try:
        if args.quiet:
            results, outlines = assemble_in_simulation(sol, cfg, args.pieces, seed=args.seed)
        else:
            update, bar = _progress("matings")
            with bar:
                results, outlines = assemble_in_simulation(sol, cfg, args.pieces, seed=args.seed, progress=update)
    except ValueError as e:
        raise UsageError(f"{args.solution}: {e}") from None
    counts: dict[str, int] = {}
    for r in results:
        v = r.verdict.value if r.verdict else (r.note or "first piece / no placed neighbour")
        counts[v] = counts.get(v, 0) + 1
        if not args.quiet:
            with_ = f"with piece {r.neighbour}" if r.neighbour is not None else "placed alone"
            print(f"piece {r.piece} at ({r.row}, {r.col}) {with_}: {v}"
                  + (f" after {r.slides} transition slides" if r.slides else ""))
    from .files import write_image
    from .robot.assembly import final_outlines
    from .robot.render import render_final_state

    img = None if args.drawing else render_final_state(
        final_outlines(results, outlines), {r.piece: r.verdict.value if r.verdict else None for r in results})
    how = "MuJoCo offscreen rendering of the final state"
    if img is None:
        img, how = draw_assembly(results, outlines)[..., ::-1], "top-down drawing"   # BGR -> RGB
    write_image(out, img)
    print(f"{len(results)} pieces, verdicts {counts}; wrote {out} ({how}: green correct, red incorrect, yellow "
          "undecidable, grey not mated)")
    return 0 if all(r.verdict in (None,) or r.verdict.value == "correct" for r in results) else 1


# ---------------------------------------------------------------- main -----

def _add_strategy_option(p: argparse.ArgumentParser) -> None:
    """The mating strategy option shared by the robot commands."""
    p.add_argument("--strategy", default="transition", choices=("guarded", "transition", "tilted", "fine"),
                   help="guarded: the guarded move down alone; transition: then transition moves that remove "
                   "the translation error; tilted: the same with P2 tilted 3 degrees, its edge nearest P1 down, "
                   "tilted back once it drops; fine: when the transition moves fail, turn P2 against the elbow "
                   "hit the torque shows and try again (default: %(default)s)")


def _add_vision_options(p: argparse.ArgumentParser, out_default: str, workers_help: str) -> None:
    """Options shared by the commands that run the vision stage (inspect, match, solve)."""
    p.add_argument("--out", default=out_default, help="output folder (default: %(default)s)")
    p.add_argument("--back", action="store_true", help="the scans show the pieces' backs (mirror images)")
    p.add_argument("--smoothing", default="none", choices=("none", "strip", "gaussian"),
                   help="boundary smoothing for the sides: none (default, measured best), strip (the paper's "
                   "shortest path in the 2-epsilon strip) or gaussian")
    p.add_argument("--samples", type=int_in(8, 1024), default=64, help="points per side (default: %(default)s)")
    p.add_argument("--scale-tolerance", type=float_in(0, 1), default=0.06, metavar="F",
                   help="photos whose pieces look more than this fraction larger or smaller than the rest "
                   "(taken from another distance) are brought to one scale; 0: never (default: %(default)s)")
    p.add_argument("--max-pixels", type=float_in(0.01, 2000), default=DEFAULT_MAX_MEGAPIXELS, metavar="MP",
                   help="refuse images larger than this many megapixels, read from the file's header before "
                   "decoding (a 600 dpi A4 scan is 35; default: %(default)s)")
    p.add_argument("--workers", type=WORKERS, default=None, help=workers_help)
    p.add_argument("--force", action="store_true", help="replace earlier results in the output folder, once the "
                   "new ones are complete")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def build_parser() -> argparse.ArgumentParser:
    from .synth import BACKGROUNDS, PICTURES

    p = _Parser(prog="jigsolve", description="Solve apictorial jigsaw puzzles from scans of the loose pieces "
                "(after Burdea & Wolfson, 1989).")
    p.add_argument("--version", action="version", version=f"jigsolve {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    g = sub.add_parser("generate", help="cut a synthetic puzzle and simulate scans of its pieces, with ground truth",
                       description="Cut a synthetic R x C puzzle into classic pieces and write simulated scans of "
                       "the loose pieces (scan_NNN.png), ground_truth.json and cut.svg (the cut lines, in mm).")
    g.add_argument("--out", default="synthetic", help="output folder (default: %(default)s)")
    g.add_argument("--rows", type=int_in(1, 1000), default=8, help="rows of pieces (default: %(default)s)")
    g.add_argument("--cols", type=int_in(1, 1000), default=13, help="columns of pieces (default: %(default)s)")
    g.add_argument("--seed", type=SEED, default=0, help="random seed; everything is reproducible from it")
    g.add_argument("--similar", action="store_true", help="nearly identical tabs (the paper's hard case)")
    g.add_argument("--per-sheet", type=int_in(1, 1000), default=12, help="pieces per scanned image; 1 = one image per piece "
                   "(default: %(default)s)")
    g.add_argument("--background", default="black", help=f"background colour: {', '.join(BACKGROUNDS)} or #RRGGBB "
                   "(default: %(default)s)")
    g.add_argument("--picture", default="plain", choices=PICTURES, help="plain white pieces or a printed "
                   "scikit-image sample picture (default: %(default)s)")
    g.add_argument("--px", type=float_in(40, 2000), default=250.0, help="pixels across a piece, i.e. a grid cell without its "
                   "tabs (default: %(default)s)")
    g.add_argument("--back", action="store_true", help="scan the backs: mirrored outlines, plain grey card")
    g.add_argument("--noise", type=float_in(0, 10), default=1.0, help="scale of blur, sensor noise, uneven lighting and JPEG "
                   "artefacts; 0 = clean (default: %(default)s)")
    g.add_argument("--puzzles", type=int_in(1, 50), default=1, help="mix this many different puzzles (default: %(default)s)")
    g.add_argument("--cell-mm", type=float_in(0, 1000, lo_open=True), default=25.0, help="cell size in cut.svg, mm (default: %(default)s)")
    g.add_argument("--force", action="store_true", help="replace an earlier generated set in the output folder")
    g.add_argument("--workers", type=WORKERS, default=None, help="processes rendering sheets (default: all cores)")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g.set_defaults(func=cmd_generate)

    s = sub.add_parser("score", help="score a solution against the ground truth",
                       description="Compare SOLUTION with TRUTH (both jigsolve-solution/1 JSON): neighbour "
                       "accuracy, direct accuracy, perfect, placed and unplaced counts.")
    s.add_argument("solution", help="solution JSON (sources resolved from the current folder)")
    s.add_argument("truth", help="ground-truth JSON (sources resolved from its own folder)")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--allow-mirror", action="store_true", help="also accept a mirrored solution")
    s.set_defaults(func=cmd_score)

    i = sub.add_parser("inspect", help="find the pieces in scans: corners, sides and their classes",
                       description="Find every piece in the scans (image files or folders of them): its outline, "
                       "four corners and four sides classed flat/tab/blank. Writes DIR/pieces.json and an overlay "
                       "PNG per image. Blobs that are no piece are listed in pieces.json under 'rejected' with the "
                       "reason. Exit code 1 when some input could not be read.")
    i.add_argument("inputs", nargs="+", metavar="INPUT", help="image files (png, jpg, tiff, bmp) or folders")
    _add_vision_options(i, "inspect", "processes segmenting images (default: all cores)")
    i.set_defaults(func=cmd_inspect)

    m = sub.add_parser("match", help="score every compatible pair of sides (local matching)",
                       description="Find the pieces (as inspect) or read them from a pieces.json, then score every "
                       "tab against every compatible blank by least squares and keep each side's best "
                       "candidates with their rigid motions in DIR/candidates.json.")
    m.add_argument("inputs", nargs="+", metavar="INPUT", help="image files or folders, or one pieces.json")
    _add_vision_options(m, "match", "threads/processes (default: all cores)")
    m.add_argument("--slack", type=int_in(0, 16), default=0, help="samples left out at each end of a side, which may "
                   "then slide (default: %(default)s, measured best)")
    m.add_argument("--top-k", type=int_in(1, 1000), default=None, help="candidates kept per side (default: as the solver keeps)")
    m.add_argument("--dask", default=None, metavar="ADDRESS", help="dask.distributed scheduler to run on, "
                   "e.g. tcp://host:8786")
    _add_picture_option(m)
    m.set_defaults(func=cmd_match)

    v = sub.add_parser("solve", help="the main job: solve the puzzle in the scans",
                       description="Find the pieces (as inspect), score every pair of sides, assemble the frame "
                       "(asymmetric TSP) and the interior (beam search), and write DIR/solution.json, "
                       "solution.png (the assembled puzzle), assembly_map_*.png (each scan with every piece's "
                       "target row, column and turn) and report.html. Exit code 0 for a complete solution, 1 for "
                       "a partial one, 2 for unusable input.")
    v.add_argument("inputs", nargs="+", metavar="INPUT", help="image files (png, jpg, tiff, bmp) or folders")
    _add_vision_options(v, "solved", "processes/threads (default: all cores)")
    v.add_argument("--rows", type=int_in(2, MAX_GRID), default=None, help="rows of the puzzle (default: from the frame; give "
                   "--rows and --cols when pieces are missing from the box, or pieces of another puzzle are mixed in)")
    v.add_argument("--cols", type=int_in(2, MAX_GRID), default=None, help="columns of the puzzle (default: from the frame)")
    v.add_argument("--kbest", type=int_in(1, 100_000), default=200, help="partial solutions kept by the beam search "
                   "(the paper's KBEST; default: %(default)s)")
    v.add_argument("--loop-closure", default="auto", choices=("auto", "on", "off"),
                   help="check every 2 x 2 block of pieces for a consistent pose and also fill the whole grid at "
                   "once (for similar shapes); auto: when the side scores are ambiguous (default: %(default)s)")
    _add_picture_option(v)
    v.set_defaults(func=cmd_solve)

    d = sub.add_parser("demo", help="the built-in default job (make demo)",
                       description="Generate the paper's 8 x 13 = 104-piece puzzle as simulated scans into "
                       "DIR/scans, solve it into DIR/solved and score the solution against the ground truth.")
    d.add_argument("--out", default="demo", help="output folder, replaced on each run (default: %(default)s)")
    d.add_argument("--seed", type=SEED, default=0, help="random seed (default: %(default)s)")
    d.add_argument("--workers", type=WORKERS, default=None, help="processes (default: all cores)")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_demo)

    r = sub.add_parser("robot", help="simulated force-guided assembly (MuJoCo)",
                       description="Experiments with a simulated Cartesian robot that mates pieces by force "
                       "sensing (Burdea & Wolfson, III).")
    rsub = r.add_subparsers(dest="robot_command", metavar="COMMAND")
    rs = rsub.add_parser("sweep", help="success rate against injected rotation error",
                         description="Mate two generated pieces many times with a rotation error of each angle "
                         "(random sign, small random translation error) and report how often the robot's own "
                         "verdict is that the piece went in.")
    rs.add_argument("--angles", default="0,1,2,3,4,5,6", help="rotation errors, degrees, comma-separated "
                    "(default: %(default)s)")
    rs.add_argument("--trials", type=int_in(1, 10_000), default=20, help="trials per angle (default: %(default)s)")
    rs.add_argument("--seed", type=SEED, default=0, help="random seed (default: %(default)s)")
    _add_strategy_option(rs)
    rs.add_argument("--json", action="store_true", help="print one JSON object: angle -> success rate")
    rs.add_argument("--quiet", action="store_true", help="no progress bar")
    rs.set_defaults(func=cmd_robot_sweep)
    ra = rsub.add_parser("assemble", help="assemble a solved puzzle piece by piece in simulation",
                         description="Mate every piece of SOLUTION.json, in row-major order, with a neighbour "
                         "placed before it, at the pose the solution gives it plus a random robot error; report "
                         "each mating's verdict and write a top-down drawing of the result. Exit code 0 when every "
                         "mating is verified correct, 1 otherwise, 2 for unusable input.")
    ra.add_argument("solution", metavar="SOLUTION.json", help="a solution written by jigsolve solve")
    ra.add_argument("--pieces", type=int_in(1, 1_000_000), default=None, help="only the first N pieces (default: all)")
    ra.add_argument("--out", default="robot_assembly.png", help="the drawing to write (default: %(default)s)")
    ra.add_argument("--cell-mm", type=float_in(5, 200), default=25.0, help="size of a grid cell in mm (default: %(default)s)")
    _add_strategy_option(ra)
    ra.add_argument("--seed", type=SEED, default=0, help="random seed of the robot errors (default: %(default)s)")
    ra.add_argument("--force", action="store_true", help="replace an existing picture")
    ra.add_argument("--drawing", action="store_true", help="draw the pieces instead of rendering with MuJoCo "
                    "(the default falls back to the drawing where OpenGL is missing)")
    ra.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    ra.set_defaults(func=cmd_robot_assemble)
    r.set_defaults(func=lambda a: (r.print_help(), 2)[1])
    return p


def _tolerant_streams() -> None:
    """Print any file name, even one that is not valid UTF-8, instead of failing on it."""
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            with contextlib.suppress(Exception):
                stream.reconfigure(errors="backslashreplace")


def _silence_stdout() -> None:
    """After a closed pipe or a full disk on stdout: nothing more is written there, not even at exit."""
    with contextlib.suppress(Exception):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def _save_traceback() -> Path | None:
    """Write the current exception's traceback to a file in the temporary folder; its path, or None."""
    import tempfile
    import time
    import traceback

    path = Path(tempfile.gettempdir()) / f"jigsolve-error-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.txt"
    try:
        path.write_text(f"jigsolve {__version__}, argv {sys.argv!r}\n" + traceback.format_exc(),
                        errors="backslashreplace")
    except OSError:
        return None
    return path


def _internal_error(e: BaseException, debug: bool) -> int:
    """One line for an error that is jigsolve's, not the user's: where the traceback went. Exit code 3."""
    if debug:
        import traceback

        traceback.print_exc()
        return 3
    where = _save_traceback()
    first = (str(e).splitlines() or [""])[0][:200]
    saved = f"the full traceback is in {where}" if where else "the traceback could not be saved"
    print(f"jigsolve: internal error ({type(e).__name__}{': ' + first if first else ''}); {saved}; run with "
          "--debug to see it here, and please report it", file=sys.stderr)
    return 3


def run_command(argv: list[str]) -> int:
    """Parse ``argv`` and run its command; errors the user can cause become UsageError."""
    from .files import OutputError

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return args.func(args)
    except OutputError as e:
        raise UsageError(str(e)) from None
    except MemoryError:
        raise UsageError("out of memory: the input is too large for this machine (see --max-pixels)") from None
    except OSError as e:
        if isinstance(e, BrokenPipeError) or e.errno in (errno.EPIPE, errno.ENOSPC, errno.EIO) and e.filename is None:
            raise
        what = f"{e.filename}: " if e.filename else ""
        raise UsageError(f"{what}{e.strerror or e}") from None


def main(argv: list[str] | None = None) -> int:
    """The ``jigsolve`` command.  Exit codes: 0 done, 1 partial, 2 bad input, 3 internal error, 130 Ctrl-C."""
    _tolerant_streams()
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("JIGSOLVE_DEBUG") == "1"
    argv = [a for a in argv if a != "--debug"]
    try:
        code = run_command(argv)
        sys.stdout.flush()
        return code
    except UsageError as e:
        msg = str(e)
        print(msg if msg.startswith("jigsolve") else f"jigsolve: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("jigsolve: interrupted; earlier results left as they were", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return 141
    except OSError as e:   # writing to stdout failed: a full disk, a closed terminal
        _silence_stdout()
        print(f"jigsolve: cannot write the output: {e.strerror or e}", file=sys.stderr)
        return 2
    except SystemExit as e:   # --help and --version
        return e.code if isinstance(e.code, int) else 0
    except Exception as e:  # noqa: BLE001 - the one place that turns a bug into one line
        return _internal_error(e, debug)


if __name__ == "__main__":
    sys.exit(main())
