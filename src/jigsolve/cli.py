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


def grid_list(text: str) -> tuple[tuple[int, int], ...]:
    """An argparse type: grids as ROWSxCOLS separated by commas (``6x8,8x13``), each side 1 to 1000."""
    grids = []
    for part in text.split(","):
        rows, x, cols = part.strip().lower().partition("x")
        if not (x and rows.isdigit() and cols.isdigit() and 1 <= int(rows) <= 1000 and 1 <= int(cols) <= 1000):
            raise argparse.ArgumentTypeError(f"must be grids like 6x8,8x13 (rows and columns 1 to 1000 each), got "
                                             f"{_shown(text)}")
        grids.append((int(rows), int(cols)))
    if len(grids) > 50:
        raise argparse.ArgumentTypeError(f"at most 50 grids, got {len(grids)}")
    return tuple(grids)
MAX_GRID = 1000              # rows or columns of a puzzle to solve
MAX_GENERATED_PIECES = 20_000
MAX_SHEET_PIXELS = 80_000_000   # a rendered sheet holds 12 bytes a pixel in floats, plus its copies
DEFAULT_MAX_MEGAPIXELS = 150.0


# ------------------------------------------------------------ generate -----

def _workers(n: int | None) -> int:
    """Worker processes: all cores by default."""
    return (os.cpu_count() or 1) if n is None else n   # the parser has checked n >= 1


def prepare_folder(out: Path, force: bool, is_ours) -> None:
    """Check the output folder before any work (:func:`jigsolve.outputs.check_folder`), in the CLI's words."""
    from .outputs import EarlierResults, check_folder

    try:
        check_folder(out, force, is_ours)
    except EarlierResults as e:
        raise UsageError(f"{e}; pass --force to replace them") from None


def prepare_output_dir(out: Path, force: bool) -> None:
    """Check ``generate``'s output folder (only an earlier generated set may be replaced, with ``force``)."""
    from .outputs import is_generated

    prepare_folder(out, force, is_generated)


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


def _picture_line(pic: dict) -> str:
    """Why the picture cue was used, from ``stats.assembly.picture``."""
    why = []
    if "confident_colour_ratio" in pic:
        why.append(f"the surest matings differ in colour {pic['confident_colour_ratio']:.2f} times as much as "
                   "a typical pair")
    if pic.get("evident_matings"):
        why.append(f"{pic['evident_matings']} sides have a clear mutual best mate by colour alone")
    depths, mutual = pic.get("colour_depths_px"), pic.get("mutual_by_depth") or {}
    if isinstance(depths, list) and mutual:
        why.append(f"the colours read {' and '.join(f'{d:g}' for d in depths)} px in, where "
                   f"{mutual['deep']:.0%} of the sides have a mutual best mate against {mutual['near']:.0%} nearer "
                   "the cut")
    return "; ".join(why) or "asked for"


def synth_config_from_args(args: argparse.Namespace):
    """The generator's SynthConfig from ``generate``'s options."""
    from .synth import CutConfig, ScanConfig, SynthConfig

    try:
        return SynthConfig(
            cut=CutConfig(rows=args.rows, cols=args.cols, similar=args.similar, template=args.template),
            scan=ScanConfig(px=args.px, per_sheet=args.per_sheet, background=args.background, picture=args.picture,
                            back=args.back, noise=args.noise, shadow=args.shadow),
            puzzles=args.puzzles,
            seed=args.seed,
            cell_mm=args.cell_mm,
            grids=args.grids,
        )
    except ValueError as e:
        raise UsageError(f"jigsolve generate: {e}") from None


def run_generate(config, out: Path, force: bool, quiet: bool = False, workers: int = 1) -> dict:
    """Cut, lay out and render a synthetic set into ``out`` (staged: earlier sets are replaced only when
    complete); its description."""
    from .files import staged_folder
    from .outputs import is_generated
    from .synth import describe, make_synth

    prepare_output_dir(out, force)
    n = sum(cut.rows * cut.cols for cut in config.cut_configs)
    if n > MAX_GENERATED_PIECES:
        raise UsageError(f"jigsolve generate: {n} pieces asked for; at most {MAX_GENERATED_PIECES} (fewer --rows, "
                         "--cols or --puzzles)")
    synth = make_synth(config)
    big = max(synth.sheets, key=lambda sh: sh.size[0] * sh.size[1])
    if big.size[0] * big.size[1] > MAX_SHEET_PIXELS:
        raise UsageError(f"jigsolve generate: a sheet of {big.size[0]} x {big.size[1]} pixels would be rendered; at "
                         f"most {MAX_SHEET_PIXELS / 1e6:.0f} megapixels (fewer --per-sheet or a smaller --px)")
    with staged_folder(out, is_generated) as stage:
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
    """``jigsolve generate``."""
    info = run_generate(synth_config_from_args(args), Path(args.out), args.force, args.quiet, _workers(args.workers))
    print(f"wrote {info['pieces']} pieces ({info['corner']} corner, {info['edge']} edge, {info['interior']} interior) "
          f"of {info['puzzles']} puzzle(s) on {info['sheets']} scans to {info['out']}/, "
          f"with ground_truth.json and cut.svg")
    return 0


# --------------------------------------------------------------- score -----

def cmd_score(args: argparse.Namespace) -> int:
    """``jigsolve score``: a solution against a ground truth."""
    from .model import read_solution
    from .score import format_score, score, score_fragments

    try:
        sol = read_solution(args.solution)
        truth = read_solution(args.truth)
    except ValueError as e:
        raise UsageError(f"jigsolve score: {e}") from None
    if not truth.puzzles:
        raise UsageError(f"jigsolve score: {args.truth} holds no puzzle to score against")
    sc = score(sol, truth, allow_mirror=args.allow_mirror, solution_dir=None, truth_dir=Path(args.truth).parent)
    # Clusters (no frame): each pair of neighbours judged on its own, whatever cluster it is in.
    fs = score_fragments(sol, truth, args.allow_mirror, None, Path(args.truth).parent)
    adj = {"true_adjacencies": fs.true_adjacencies, "found": fs.found, "made": fs.made, "wrong": fs.wrong}
    if args.json:
        print(json.dumps({**sc.as_dict(), "adjacencies": adj}))
    else:
        print(format_score(sc))
        print(f"adjacencies: {fs.found} of {fs.true_adjacencies} true ones found, {fs.wrong} of {fs.made} made wrong")
    return 0


# ------------------------------------------------------------- inspect -----

def vision_config_from_args(args: argparse.Namespace):
    """The VisionConfig from the options shared by inspect, match and solve."""
    from dataclasses import replace

    from .vision import SideConfig, VisionConfig

    try:
        return VisionConfig(smoothing=args.smoothing, back=args.back, sides=replace(SideConfig(), samples=args.samples),
                            scale_tolerance=args.scale_tolerance, max_pixels=int(args.max_pixels * 1e6))
    except ValueError as e:
        raise UsageError(f"jigsolve: {e}") from None


def _stage_progress(prog):
    """A ``progress(stage, done, total)`` callback drawing one rich bar per stage."""
    tasks: dict[str, int] = {}

    def update(stage: str, done: int, total: int) -> None:
        if stage not in tasks:
            tasks[stage] = prog.add_task(stage, total=total)
        prog.update(tasks[stage], completed=done, total=total)
    return update


def _with_progress(quiet: bool, call):
    """Run ``call(progress)`` with rich progress bars on stderr, or with none when ``quiet``."""
    if quiet:
        return call(None)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=Console(stderr=True)) as prog:
        return call(_stage_progress(prog))


def _library_call(call):
    """Run a library call; its InputError (unusable input) becomes the CLI's one line and exit 2."""
    from .api import InputError

    try:
        return call()
    except InputError as e:
        raise UsageError(str(e).replace("rows and cols", "--rows and --cols")) from None


@contextlib.contextmanager
def dask_connection(address: str | None):
    """``--dask``: a client of the scheduler, connected once for the whole command (None without it)."""
    if address is None:
        yield None
        return
    from .parallel import dask_client

    with contextlib.ExitStack() as stack:
        try:
            client = stack.enter_context(dask_client(address, "--dask"))
        except ValueError as e:
            raise UsageError(f"--dask: {e}") from None
        yield client


def run_vision(inputs: list[str], cfg, quiet: bool, workers: int = 1, dask=None):
    """The vision stage with progress bars and its warnings printed; (result, input errors)."""
    from . import api

    result = _library_call(lambda: _with_progress(
        quiet, lambda progress: api.inspect(inputs, config=cfg, workers=workers, progress=progress,
                                            dask_address=dask)))
    for line in result.warnings:   # an image with no pieces, photos at another scale...
        print(f"warning: {line}", file=sys.stderr)
    return result, list(result.errors)


def cmd_inspect(args: argparse.Namespace) -> int:
    """``jigsolve inspect``: the vision stage and its overlays."""
    from .outputs import is_inspect_output, save_inspect

    out = Path(args.out)
    prepare_folder(out, args.force, is_inspect_output)
    with dask_connection(args.dask) as dask:
        result, errors = run_vision(args.inputs, vision_config_from_args(args), args.quiet, _workers(args.workers),
                                    dask)
    for line in errors:
        print(f"error: {line}", file=sys.stderr)
    save_inspect(result, out, force=True)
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

def cmd_match(args: argparse.Namespace) -> int:
    """``jigsolve match``: every pair of sides scored, from scans or a pieces.json."""
    from dataclasses import replace

    from . import api
    from .files import staged_folder, write_bytes_atomic
    from .match import MatchConfig, PictureConfig, candidates_to_dict
    from .model import json_bytes, read_solution, write_solution
    from .outputs import is_match_output

    out = Path(args.out)
    prepare_folder(out, args.force, is_match_output)
    errors: list[str] = []
    from_json = len(args.inputs) == 1 and args.inputs[0].endswith(".json")
    sol = None
    if from_json:
        try:
            pieces = list(read_solution(args.inputs[0]).pieces)
        except ValueError as e:
            raise UsageError(f"jigsolve match: {e}") from None
    with dask_connection(args.dask) as dask:
        if not from_json:
            result, errors = run_vision(args.inputs, vision_config_from_args(args), args.quiet,
                                        _workers(args.workers), dask)
            for line in errors:
                print(f"error: {line}", file=sys.stderr)
            sol = result.solution
            pieces = list(sol.pieces)
        try:
            cfg = replace(MatchConfig(), slack=args.slack, top_k=args.top_k or MatchConfig().top_k,
                          picture=replace(PictureConfig(), mode=args.picture))
            cand = api.match(pieces, config=cfg, workers=_workers(args.workers), dask_address=dask)
        except ValueError as e:
            raise UsageError(f"jigsolve match: {e}") from None
    same_input = sol is None and Path(args.inputs[0]).resolve() == (out / "pieces.json").resolve()
    keep = ("pieces.json",) if same_input else ()
    with staged_folder(out, is_match_output, keep=keep) as stage:   # the input pieces.json is never lost
        if sol is not None:
            write_solution(sol, stage / "pieces.json")
        write_bytes_atomic(stage / "candidates.json", json_bytes(candidates_to_dict(cand)))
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
                   "colours tell the matings the shapes are surest of from the rest, mate sides by themselves or "
                   "add mutual best matings to the shapes'; never for backs (default: %(default)s)")


# --------------------------------------------------------------- solve -----

def solve_config_from_args(args: argparse.Namespace):
    """The library's SolveConfig from the solve command's options."""
    from dataclasses import replace

    from .api import SolveConfig
    from .assemble import AssemblyConfig
    from .assemble.interior import BeamConfig
    from .match import MatchConfig, PictureConfig

    try:
        assembly = AssemblyConfig(beam=replace(BeamConfig(), kbest=args.kbest), loop_closure=args.loop_closure,
                                  match=replace(MatchConfig(), picture=replace(PictureConfig(), mode=args.picture)),
                                  frame_free="on" if args.no_frame else "auto")
    except ValueError as e:
        raise UsageError(f"jigsolve solve: {e}") from None
    return SolveConfig(vision=vision_config_from_args(args), assembly=assembly)


def run_solve(inputs: list[str], out: Path, config, rows, cols, workers: int, quiet: bool, puzzles=None,
              verify=None, rounds: int = 6, grids=(), dask=None):
    """The main job with progress bars: :func:`jigsolve.solve`, then every output into ``out``; the Result."""
    from . import api
    from .outputs import save_solve

    with dask_connection(dask) as client:
        result = _library_call(lambda: _with_progress(quiet, lambda progress: api.solve(
            inputs, rows=rows, cols=cols, puzzles=puzzles, grids=grids, config=config, workers=workers,
            progress=progress, verify=verify, rounds=rounds, dask_address=client)))
    for line in result.warnings:
        print(f"warning: {line}", file=sys.stderr)
    save_solve(result, out, force=True)
    return result


def _placed_line(result) -> str:
    """What was placed where: one grid, several clusters without a frame, or a grid and clusters of leftovers."""
    sol = result.solution
    sizes = [len(pz.placements) for pz in sol.puzzles]
    mixed = sol.stats.get("assembly", {}).get("puzzles")
    if mixed:
        grids = ", ".join(f"{pz.rows} x {pz.cols} with {len(pz.placements)} "
                          f"({'complete' if m['complete'] else 'partial'})" for pz, m in zip(sol.puzzles, mixed))
        line = f"placed {sum(sizes[:len(mixed)])} of {len(sol.pieces)} pieces in {len(mixed)} puzzles: {grids}"
        if len(sizes) > len(mixed):
            line += (f"; and {sum(sizes[len(mixed):])} of the pieces left over in {len(sizes) - len(mixed)} "
                     f"clusters (puzzles {len(mixed) + 1} on, on solution.png)")
        return line
    clusters = f"{len(sizes)} separate clusters of {', '.join(map(str, sizes))} pieces (numbered on solution.png)"
    if "frame_free" in sol.stats.get("assembly", {}) and len(sizes) > 1:
        return f"placed {sum(sizes)} of {len(sol.pieces)} pieces without a frame in {clusters}"
    pz = sol.puzzles[0]
    line = (f"placed {sizes[0]} of {len(sol.pieces)} pieces in a {pz.rows} x {pz.cols} grid "
            f"({'complete' if result.complete else 'partial'})")
    if len(sizes) > 1:
        line += (f", and {sum(sizes[1:])} of the pieces it left over in {len(sizes) - 1} clusters of "
                 f"{', '.join(map(str, sizes[1:]))} pieces (2 on, on solution.png)")
    return line


def _verifier(spec: str):
    """The verifier ``--verify`` names (:func:`jigsolve.api.make_verifier`); ask needs a terminal."""
    import tempfile

    from . import api

    folder = None
    if spec == "ask":
        if not sys.stdin.isatty():
            raise UsageError("--verify ask puts each mating to you in the terminal: run it in one (stdin is not)")
        folder = tempfile.mkdtemp(prefix="jigsolve-verify-")
        print(f"each mating to verify is drawn in {folder}/", file=sys.stderr)
    return _library_call(lambda: api.make_verifier(spec, folder))


def cmd_solve(args: argparse.Namespace) -> int:
    """``jigsolve solve``: the main job."""
    from .outputs import is_solve_output

    if (args.rows is None) != (args.cols is None):
        raise UsageError("give both --rows and --cols, or neither")
    out = Path(args.out)
    prepare_folder(out, args.force, is_solve_output)
    if args.puzzles is not None and args.puzzles > 1 and args.rows is not None:
        raise UsageError("--rows and --cols are one puzzle's grid: give them or --puzzles, not both")
    if args.grids and (args.rows is not None or (args.puzzles is not None and args.puzzles != len(args.grids))):
        raise UsageError(f"--grids gives {len(args.grids)} puzzles' grids: give no --rows and --cols, and no other "
                         "--puzzles")
    verify = _verifier(args.verify) if args.verify else None
    result = run_solve(args.inputs, out, solve_config_from_args(args), args.rows, args.cols,
                       _workers(args.workers), args.quiet or args.verify == "ask", args.puzzles, verify, args.rounds,
                       args.grids, args.dask)
    for r in result.solution.stats.get("verification", []):
        print(f"verification round {r['round']}: {r['matings']} matings, {r['verified']} verified ({r['correct']} "
              f"correct, {r['incorrect']} incorrect, {r['undecidable']} undecidable), cost {r['cost']:g}, "
              f"{r['changed']} cells changed" + (": every mating verified correct" if r["all_correct"] else ""))
    for line in result.errors:
        print(f"error: {line}", file=sys.stderr)
    sol = result.solution
    if sol.puzzles:
        print(f"{_placed_line(result)}; timings {result.timings}")
    pic = sol.stats.get("assembly", {}).get("picture", {})
    if pic.get("used"):
        print(f"the picture cue was used: {_picture_line(pic)} (--picture off matches shapes alone)")
    for m in result.messages:
        print(f"warning: {m.replace('rows and cols', '--rows and --cols')}", file=sys.stderr)
    if sol.unplaced:
        print(f"warning: {len(sol.unplaced)} pieces unplaced (see solution.json)", file=sys.stderr)
    print(f"wrote {out}/solution.json, solution.png, guide.html (where each piece goes), assembly maps and report.html")
    return 0 if result.complete and not result.errors else 1


# ---------------------------------------------------------------- demo -----

def cmd_demo(args: argparse.Namespace) -> int:
    """``jigsolve demo``: the paper's 104-piece puzzle generated, solved and scored."""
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
    from .api import SolveConfig
    from .outputs import is_solve_output

    prepare_folder(solved, True, is_solve_output)
    timings = run_solve([str(scans)], solved, SolveConfig(), None, None, workers, args.quiet).timings
    sc = score(read_solution(solved / "solution.json"), read_solution(scans / "ground_truth.json"),
               truth_dir=scans)
    print(f"demo: solved into {solved}/ (solution.json, solution.png, guide.html, assembly maps, report.html); "
          f"timings {timings}")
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
    """``jigsolve robot sweep``: the robot's success against rotation error."""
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
    """``jigsolve robot assemble``: a solution's pieces mated one by one in simulation."""
    from .model import read_solution
    from .robot.assembly import assemble_in_simulation, draw_assembly
    from .robot.experiments import SweepConfig

    if args.pieces is not None and args.pieces < 1:
        raise UsageError(f"--pieces must be at least 1, got {args.pieces}")
    out = _new_file(args.out, "--out", (".png",), args.force)
    video = _new_file(args.video, "--video", (".mp4", ".gif"), args.force) if args.video else None
    try:
        sol = read_solution(args.solution)
    except (OSError, ValueError) as e:
        raise UsageError(str(e)) from None
    cfg = SweepConfig(strategy=args.strategy, cell_mm=args.cell_mm)
    record = video is not None
    try:
        if args.quiet:
            results, outlines = assemble_in_simulation(sol, cfg, args.pieces, seed=args.seed, record=record)
        else:
            update, bar = _progress("matings")
            with bar:
                results, outlines = assemble_in_simulation(sol, cfg, args.pieces, seed=args.seed, progress=update,
                                                           record=record)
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
    if video is not None:
        _write_video(results, outlines, video, cfg, args.quiet)
    return 0 if all(r.verdict in (None,) or r.verdict.value == "correct" for r in results) else 1


def _new_file(name: str, option: str, suffixes: tuple[str, ...], force: bool) -> Path:
    """A file the command is to write: of one of ``suffixes``, in a writable folder, replaced only with --force."""
    path = Path(name)
    if path.suffix.lower() not in suffixes:
        raise UsageError(f"{option} must name a {' or '.join(suffixes)} file, got {path}")
    if path.is_dir():
        raise UsageError(f"{option} {path} is a folder; name a {suffixes[0]} file")
    if path.exists() and not force:
        raise UsageError(f"{path} exists; pass --force to replace it")
    if not path.parent.is_dir():
        raise UsageError(f"{option} {path}: the folder {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK):
        raise UsageError(f"{option} {path}: the folder {path.parent} is not writable")
    return path


def _write_video(results, outlines, video: Path, cfg, quiet: bool) -> None:
    """``robot assemble --video``: the assembly rendered frame by frame (:func:`jigsolve.robot.video.render_video`)."""
    import time

    from .robot.video import render_video

    t = time.perf_counter()
    try:
        if quiet:
            info = render_video(results, outlines, video, cfg.scene)
        else:
            update, bar = _progress("video frames")
            with bar:
                info = render_video(results, outlines, video, cfg.scene, progress=update)
    except (RuntimeError, OSError) as e:
        raise UsageError(f"--video {video}: {e}") from None
    print(f"wrote {video}: {info['frames']} frames, {info['seconds']} s of video ({info['codec']}), "
          f"{info['bytes'] / 1e6:.1f} MB, rendered in {time.perf_counter() - t:.1f} s")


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
    p.add_argument("--dask", default=None, metavar="ADDRESS", help="a dask.distributed scheduler, e.g. "
                   "tcp://host:8786: each image is segmented on its workers (sent to them: they need not see the "
                   "files) and the pairs of sides scored there; the result is the same (needs the dask extra)")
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


def _add_generate(sub) -> None:
    """The generate command's options."""
    from .synth import BACKGROUNDS, PICTURES

    g = sub.add_parser("generate", help="cut a synthetic puzzle and simulate scans of its pieces, with ground truth",
                       description="Cut a synthetic R x C puzzle into classic pieces and write simulated scans of "
                       "the loose pieces (scan_NNN.png), ground_truth.json and cut.svg (the cut lines, in mm).")
    g.add_argument("--out", default="synthetic", help="output folder (default: %(default)s)")
    g.add_argument("--rows", type=int_in(1, 1000), default=8, help="rows of pieces (default: %(default)s)")
    g.add_argument("--cols", type=int_in(1, 1000), default=13, help="columns of pieces (default: %(default)s)")
    g.add_argument("--seed", type=SEED, default=0, help="random seed; everything is reproducible from it")
    g.add_argument("--similar", action="store_true", help="nearly identical tabs (the paper's hard case)")
    g.add_argument("--template", action="store_true", help="every piece cut from one template on a regular grid, "
                   "tabs and blanks alternating: only the picture tells the pieces apart")
    g.add_argument("--per-sheet", type=int_in(1, 1000), default=12,
                   help="pieces per scanned image; 1 = one image per piece "
                   "(default: %(default)s)")
    g.add_argument("--background", default="black", help=f"background colour: {', '.join(BACKGROUNDS)} or #RRGGBB "
                   "(default: %(default)s)")
    g.add_argument("--picture", default="plain", choices=PICTURES, help="plain white pieces or a printed "
                   "scikit-image sample picture (default: %(default)s)")
    g.add_argument("--px", type=float_in(40, 2000), default=250.0,
                   help="pixels across a piece, i.e. a grid cell without its "
                   "tabs (default: %(default)s)")
    g.add_argument("--back", action="store_true", help="scan the backs: mirrored outlines, plain grey card")
    g.add_argument("--noise", type=float_in(0, 10), default=1.0,
                   help="scale of blur, sensor noise, uneven lighting and JPEG "
                   "artefacts; 0 = clean (default: %(default)s)")
    g.add_argument("--shadow", type=float_in(0, 500), default=0.0, metavar="PX",
                   help="a drop shadow this many pixels long to the left of each piece, as in a phone photo lit "
                   "from the right (shows on pale boards); 0 = none (default: %(default)s)")
    g.add_argument("--puzzles", type=int_in(1, 50), default=1,
                   help="mix this many different puzzles (default: %(default)s)")
    g.add_argument("--grids", type=grid_list, default=(), metavar="RxC,...",
                   help="mix puzzles of these grids, e.g. 6x8,8x13,12x12 (instead of --rows, --cols and --puzzles)")
    g.add_argument("--cell-mm", type=float_in(0, 1000, lo_open=True), default=25.0,
                   help="cell size in cut.svg, mm (default: %(default)s)")
    g.add_argument("--force", action="store_true", help="replace an earlier generated set in the output folder")
    g.add_argument("--workers", type=WORKERS, default=None, help="processes rendering sheets (default: all cores)")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g.set_defaults(func=cmd_generate)


def _add_score(sub) -> None:
    """The score command's options."""
    s = sub.add_parser("score", help="score a solution against the ground truth",
                       description="Compare SOLUTION with TRUTH (both jigsolve-solution/1 JSON): neighbour "
                       "accuracy, direct accuracy, perfect, placed and unplaced counts.")
    s.add_argument("solution", help="solution JSON (sources resolved from the current folder)")
    s.add_argument("truth", help="ground-truth JSON (sources resolved from its own folder)")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--allow-mirror", action="store_true", help="also accept a mirrored solution")
    s.set_defaults(func=cmd_score)


def _add_inspect(sub) -> None:
    """The inspect command's options."""
    i = sub.add_parser("inspect", help="find the pieces in scans: corners, sides and their classes",
                       description="Find every piece in the scans (image files or folders of them): its outline, "
                       "four corners and four sides classed flat/tab/blank. Writes DIR/pieces.json and an overlay "
                       "PNG per image. Blobs that are no piece are listed in pieces.json under 'rejected' with the "
                       "reason. Exit code 1 when some input could not be read.")
    i.add_argument("inputs", nargs="+", metavar="INPUT", help="image files (png, jpg, tiff, bmp) or folders")
    _add_vision_options(i, "inspect", "processes segmenting images (default: all cores)")
    i.set_defaults(func=cmd_inspect)


def _add_match(sub) -> None:
    """The match command's options."""
    m = sub.add_parser("match", help="score every compatible pair of sides (local matching)",
                       description="Find the pieces (as inspect) or read them from a pieces.json, then score every "
                       "tab against every compatible blank by least squares and keep each side's best "
                       "candidates with their rigid motions in DIR/candidates.json.")
    m.add_argument("inputs", nargs="+", metavar="INPUT", help="image files or folders, or one pieces.json")
    _add_vision_options(m, "match", "threads/processes (default: all cores)")
    m.add_argument("--slack", type=int_in(0, 16), default=0, help="samples left out at each end of a side, which may "
                   "then slide (default: %(default)s, measured best)")
    m.add_argument("--top-k", type=int_in(1, 1000), default=None,
                   help="candidates kept per side (default: as the solver keeps)")
    _add_picture_option(m)
    m.set_defaults(func=cmd_match)


def _add_solve(sub) -> None:
    """The solve command's options."""
    v = sub.add_parser("solve", help="the main job: solve the puzzle in the scans",
                       description="Find the pieces (as inspect), score every pair of sides, assemble the frame "
                       "(asymmetric TSP) and the interior (beam search), and write DIR/solution.json, "
                       "solution.png (the assembled puzzle), assembly_map_*.jpg (each scan with every piece's "
                       "target row, column and turn), guide.html (a page to open in a browser: tap a piece on a "
                       "scan to see its cell and turn, or walk through the assembly piece by piece) and report.html. "
                       "Exit code 0 for a complete solution, 1 for a partial one, 2 for unusable input.")
    v.add_argument("inputs", nargs="+", metavar="INPUT", help="image files (png, jpg, tiff, bmp) or folders")
    _add_vision_options(v, "solved", "processes/threads (default: all cores)")
    v.add_argument("--rows", type=int_in(2, MAX_GRID), default=None,
                   help="rows of the puzzle (default: from the frame; give "
                   "--rows and --cols when pieces are missing from the box, or pieces of another puzzle are mixed in)")
    v.add_argument("--cols", type=int_in(2, MAX_GRID), default=None,
                   help="columns of the puzzle (default: from the frame)")
    v.add_argument("--grids", type=grid_list, default=(), metavar="RxC,...",
                   help="several puzzles mixed and each one's grid, e.g. 8x13,6x8: a puzzle whose frame pieces are "
                   "missing is then filled from the pieces the others leave over")
    v.add_argument("--verify", default=None, metavar="VERIFIER",
                   help="the verification loop (the paper's Fig. 1): verify the matings of the solution, update the "
                   "scores, solve again. robot: the simulated force-guided robot (needs the robot extra); "
                   "truth:GROUND_TRUTH.json: the oracle of a generated set (benchmarks); ask: you answer y/n to an "
                   "image of each mating")
    v.add_argument("--rounds", type=int_in(1, 100), default=6, help="rounds of --verify at most (default: %(default)s)")
    v.add_argument("--puzzles", type=int_in(1, 100), default=None, metavar="K",
                   help="the pieces are mixed from K puzzles, each solved in its own grid (default: one, unless "
                   "the frame pieces close several frames; more than four corner pieces are needed for that)")
    v.add_argument("--kbest", type=int_in(1, 100_000), default=200, help="partial solutions kept by the beam search "
                   "(the paper's KBEST; default: %(default)s; an interior that then holds a mating that cannot be "
                   "is filled again keeping 800, unless KBEST is already as wide)")
    v.add_argument("--loop-closure", default="auto", choices=("auto", "on", "off"),
                   help="check every 2 x 2 block of pieces for a consistent pose and also fill the whole grid at "
                   "once (for similar shapes); auto: when the side scores are ambiguous (default: %(default)s)")
    v.add_argument("--no-frame", action="store_true",
                   help="assemble without the frame: clusters grown from the surest matings, each its own "
                   "puzzle in solution.json (fragments, part of a box, a broken object); without this flag it "
                   "is done when no frame can be built and no grid is given")
    _add_picture_option(v)
    v.set_defaults(func=cmd_solve)


def _add_demo(sub) -> None:
    """The demo command's options."""
    d = sub.add_parser("demo", help="the built-in default job (make demo)",
                       description="Generate the paper's 8 x 13 = 104-piece puzzle as simulated scans into "
                       "DIR/scans, solve it into DIR/solved and score the solution against the ground truth.")
    d.add_argument("--out", default="demo", help="output folder, replaced on each run (default: %(default)s)")
    d.add_argument("--seed", type=SEED, default=0, help="random seed (default: %(default)s)")
    d.add_argument("--workers", type=WORKERS, default=None, help="processes (default: all cores)")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_demo)


def _add_robot(sub) -> None:
    """The robot commands' options."""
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
    ra.add_argument("--cell-mm", type=float_in(5, 200), default=25.0,
                    help="size of a grid cell in mm (default: %(default)s)")
    _add_strategy_option(ra)
    ra.add_argument("--seed", type=SEED, default=0, help="random seed of the robot errors (default: %(default)s)")
    ra.add_argument("--video", metavar="FILE", default=None, help="also render the assembly frame by frame with "
                    "MuJoCo's offscreen renderer (MUJOCO_GL=egl), the finger force plotted beside it, into FILE "
                    "(.mp4 or .gif)")
    ra.add_argument("--force", action="store_true", help="replace an existing picture or video")
    ra.add_argument("--drawing", action="store_true", help="draw the pieces instead of rendering with MuJoCo "
                    "(the default falls back to the drawing where OpenGL is missing)")
    ra.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    ra.set_defaults(func=cmd_robot_assemble)
    def robot_help(args: argparse.Namespace) -> int:
        r.print_help()
        return 2
    r.set_defaults(func=robot_help)


def build_parser() -> argparse.ArgumentParser:
    """The whole command line: one subcommand per stage of the job, and the main job (solve)."""
    p = _Parser(prog="jigsolve", description="Solve apictorial jigsaw puzzles from scans of the loose pieces "
                "(after Burdea & Wolfson, 1989).",
                epilog="Exit codes: 0 done, 1 a partial result, 2 bad arguments or unusable input, 3 an internal "
                "error (its traceback is saved; --debug anywhere on the line prints it), 130 interrupted.")
    p.add_argument("--version", action="version", version=f"jigsolve {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in (_add_generate, _add_score, _add_inspect, _add_match, _add_solve, _add_demo, _add_robot):
        add(sub)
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
    from .extras import MissingExtra

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return args.func(args)
    except OutputError as e:
        raise UsageError(str(e)) from None
    except MissingExtra as e:
        raise UsageError(str(e)) from None
    except MemoryError:
        raise UsageError("out of memory: the input is too large for this machine (see --max-pixels)") from None
    except OSError as e:
        on_stdout = e.errno in (errno.EPIPE, errno.ENOSPC, errno.EIO) and e.filename is None
        if isinstance(e, BrokenPipeError) or on_stdout:
            raise   # main() says it about the terminal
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
