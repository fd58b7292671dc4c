"""Fuzzing every command: mutated scans, mutated JSON, hostile arguments; counts tracebacks and hangs.

    .venv/bin/python benchmarks/fuzz.py [--cases 10000] [--seed 0] [--workers 2] [--timeout 120]

Seeds (written to bench-out/fuzz/, git-ignored): a generated 2 x 3 puzzle (scan, ground truth, solution,
pieces.json) and crops of real scans from ../shared/data.  Each case mutates one seed (truncation, byte
flips, odd sizes and image modes, JSON values of the wrong type, NaN, huge numbers, deep nesting...) or
draws hostile option values, then runs one command in-process through ``jigsolve.cli.main``.  A case is a
*traceback* when main ends in exit code 3 (its internal-error line) or lets an exception out, a *hang*
when it runs past --timeout.  Ends with one JSON line: cases, tracebacks, hangs, counts per class.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import multiprocessing as mp
import os
import random
import shutil
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "fuzz"
REAL_CROPS = [("toystory-48/1.png", 0.35), ("horses-numbered-104/1.png", 0.3), ("tart-324", 0.3)]
HOSTILE = ["-1", "0", "1", "nan", "inf", "-inf", "1e309", "1e9", "abc", "", " ", "3.5", "0x10", "9" * 40,
           "-0", "2147483648", "1,2", "\x00", "é"]
CLASSES = ("image_bytes", "image_size", "image_mode", "json_bytes", "json_values", "arguments", "paths",
           "scan_sets")


class Hang(Exception):
    pass


# -------------------------------------------------------------- seeds -----

def make_seeds(root: Path) -> dict:
    """The files each case starts from; returns their paths."""
    from jigsolve.cli import main

    shutil.rmtree(root, ignore_errors=True)
    root.mkdir(parents=True)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(["generate", "--out", str(root / "synth"), "--rows", "2", "--cols", "3", "--px", "60",
                     "--quiet"]) == 0
        assert main(["solve", str(root / "synth"), "--out", str(root / "solved"), "--quiet", "--workers", "1"]) == 0
    images = [root / "synth" / "scan_001.png"]
    for name, scale in REAL_CROPS:
        src = DATA / name
        if src.is_dir():
            src = sorted(p for p in src.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg"))[0]
        img = cv2.imread(str(src))
        if img is None:
            raise SystemExit(f"fuzz: cannot read the real scan {src}; is ../shared/data there?")
        img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        h, w = img.shape[:2]
        crop = img[: h // 2, : w // 2]
        path = root / f"real_{Path(name).parts[0]}.png"
        cv2.imwrite(str(path), crop)
        images.append(path)
    return {"images": [str(p) for p in images],
            "json": [str(root / "synth" / "ground_truth.json"), str(root / "solved" / "solution.json")],
            "truth": str(root / "synth" / "ground_truth.json")}


# ----------------------------------------------------------- mutators -----

def flip_bytes(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(rng.choice([1, 2, 5, 20, 200])):
        if b:
            b[rng.randrange(len(b))] = rng.randrange(256)
    return bytes(b)


def truncate(data: bytes, rng: random.Random) -> bytes:
    return data[: rng.choice([0, 1, 8, 33, 100, len(data) // 2, max(len(data) - 1, 0)])]


def image_bytes(seed: str, rng: random.Random) -> tuple[bytes, str]:
    data = Path(seed).read_bytes()
    how = rng.choice(["flip", "truncate", "flip_header", "random", "empty", "other_suffix"])
    if how == "flip":
        return flip_bytes(data, rng), ".png"
    if how == "truncate":
        return truncate(data, rng), ".png"
    if how == "flip_header":
        return flip_bytes(data[:64], rng) + data[64:], ".png"
    if how == "random":
        return data[:8] + bytes(rng.randrange(256) for _ in range(rng.choice([10, 1000]))), ".png"
    if how == "empty":
        return b"", ".png"
    return data, rng.choice([".jpg", ".tif", ".bmp"])   # a PNG under another suffix


def image_size(seed: str, rng: random.Random) -> tuple[bytes, str]:
    img = cv2.imread(seed)
    how = rng.choice(["tiny", "strip", "tall", "stretched", "one_colour", "noise", "tile"])
    if how == "tiny":
        img = cv2.resize(img, (rng.randint(1, 12), rng.randint(1, 12)))
    elif how == "strip":
        img = img[: rng.randint(1, 4)]
    elif how == "tall":
        img = img[:, : rng.randint(1, 4)]
    elif how == "stretched":
        img = cv2.resize(img, None, fx=rng.choice([0.1, 0.25, 3.0]), fy=rng.choice([0.2, 1.0, 2.5]))
    elif how == "one_colour":
        img = np.full_like(img, rng.randrange(256))
    elif how == "noise":
        img = np.random.default_rng(rng.randrange(1 << 30)).integers(0, 256, img.shape, dtype=np.uint8)
    else:
        img = np.tile(img, (rng.randint(1, 2), rng.randint(2, 3), 1))
    ok, buf = cv2.imencode(".png", img)
    return buf.tobytes(), ".png"


def image_mode(seed: str, rng: random.Random) -> tuple[bytes, str]:
    from PIL import Image

    im = Image.open(seed).convert("RGB")
    how = rng.choice(["L", "LA", "RGBA", "P", "CMYK", "I;16", "1", "F", "tiff", "bmp", "gif", "webp"])
    buf = io.BytesIO()
    if how in ("tiff", "bmp", "gif", "webp"):
        im.save(buf, format=how.upper())
        return buf.getvalue(), {"tiff": ".tif", "bmp": ".bmp", "gif": ".png", "webp": ".png"}[how]
    if how == "CMYK":
        im.convert("CMYK").save(buf, format="JPEG")
        return buf.getvalue(), ".jpg"
    if how == "I;16":
        a = np.asarray(im.convert("L"), np.uint16) * 257
        ok, b = cv2.imencode(".png", a)
        return b.tobytes(), ".png"
    if how == "F":
        im.convert("F").save(buf, format="TIFF")
        return buf.getvalue(), ".tif"
    im.convert(how).save(buf, format="PNG")
    return buf.getvalue(), ".png"


def pasted_over(seed: str, rng: random.Random) -> np.ndarray:
    """The scan with a block of itself pasted elsewhere: pieces lying on each other, cut in two, doubled."""
    img = cv2.imread(seed)
    h, w = img.shape[:2]
    bh, bw = rng.randint(h // 8, h // 2), rng.randint(w // 8, w // 2)
    y0, x0 = rng.randrange(h - bh), rng.randrange(w - bw)
    y1, x1 = rng.randrange(h - bh), rng.randrange(w - bw)
    out = img.copy()
    out[y1:y1 + bh, x1:x1 + bw] = img[y0:y0 + bh, x0:x0 + bw]
    return out


def scan_set(rng: random.Random, seeds: dict, case: Path) -> Path:
    """A folder as a user might bring it: a scan twice, pieces over each other, unreadable files, odd names."""
    folder = case / "scans"
    folder.mkdir()
    seed = rng.choice(seeds["images"])
    how = rng.choice(["twice", "resaved_twice", "pasted", "with_junk", "odd_name", "all_junk"])
    if how in ("twice", "resaved_twice"):
        shutil.copy(seed, folder / "a.png")
        if how == "twice":
            shutil.copy(seed, folder / "b.png")
        else:
            cv2.imwrite(str(folder / "b.bmp"), cv2.imread(seed))
    elif how == "pasted":
        cv2.imwrite(str(folder / "a.png"), pasted_over(seed, rng))
    elif how == "with_junk":
        shutil.copy(seed, folder / "a.png")
        (folder / "b.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(rng.randrange(256) for _ in range(64)))
        (folder / "notes.txt").write_text("not a scan")
    elif how == "odd_name":
        shutil.copy(seed, Path(os.fsdecode(bytes(folder) + b"/\xff" + b"x" * rng.choice([1, 230]) + b".png")))
    else:
        for k in range(rng.randint(1, 3)):
            (folder / f"{k}.jpg").write_bytes(bytes(rng.randrange(256) for _ in range(rng.choice([0, 10, 500]))))
    return folder


JUNK = [None, True, -1, 0, 3.5, 1e308, "x", "", [], {}, [[]], [1], [1, 2, 3], {"a": 1}, "NaN", -(2 ** 70)]


def _mutate_value(doc, rng: random.Random, depth: int = 0):
    """Replace one value somewhere in ``doc`` (in place when possible) with junk; returns the new document."""
    if depth > 6 or not isinstance(doc, (dict, list)) or not doc or rng.random() < 0.2:
        return copy.deepcopy(rng.choice(JUNK + [float("nan"), float("inf"), [[[[[0]]]]], ["a"] * 5]))
    if isinstance(doc, dict):
        k = rng.choice(list(doc))
        if rng.random() < 0.15:
            del doc[k]
        else:
            doc[k] = _mutate_value(doc[k], rng, depth + 1)
    else:
        i = rng.randrange(len(doc))
        r = rng.random()
        if r < 0.1:
            doc.pop(i)
        elif r < 0.15:
            doc.append(copy.deepcopy(doc[i]))
        else:
            doc[i] = _mutate_value(doc[i], rng, depth + 1)
    return doc


def json_values(seed: str, rng: random.Random) -> tuple[bytes, str]:
    doc = json.loads(Path(seed).read_text())
    for _ in range(rng.choice([1, 1, 2, 4])):
        doc = _mutate_value(doc, rng)
    text = json.dumps(doc)
    if rng.random() < 0.05:
        text = "[" * 50_000 + "]" * 50_000
    return text.encode(), ".json"


def json_bytes(seed: str, rng: random.Random) -> tuple[bytes, str]:
    data = Path(seed).read_bytes()
    return (truncate(data, rng) if rng.random() < 0.5 else flip_bytes(data, rng)), ".json"


# -------------------------------------------------------------- cases -----

def make_case(k: int, seeds: dict, work: Path, seed: int) -> tuple[str, list[str]]:
    """Case ``k``: its class and the command line, with any mutated file written under ``work``."""
    rng = random.Random(seed * 1_000_003 + k)
    cls = CLASSES[k % len(CLASSES)]
    case = work / f"c{k}"
    case.mkdir(parents=True, exist_ok=True)
    out = ["--out", str(case / "out"), "--quiet", "--workers", "1"]
    if cls.startswith("image"):
        data, suffix = {"image_bytes": image_bytes, "image_size": image_size,
                        "image_mode": image_mode}[cls](rng.choice(seeds["images"]), rng)
        f = case / f"scan{suffix}"
        f.write_bytes(data)
        return cls, [rng.choice(["inspect", "solve", "match"]), str(f), *out]
    if cls.startswith("json"):
        data, _ = (json_values if cls == "json_values" else json_bytes)(rng.choice(seeds["json"]), rng)
        f = case / "doc.json"
        f.write_bytes(data)
        which = rng.choice(["score", "score_truth", "match", "robot"])
        if which == "score":
            return cls, ["score", str(f), seeds["truth"]]
        if which == "score_truth":
            return cls, ["score", seeds["json"][1], str(f), "--json"]
        if which == "match":
            return cls, ["match", str(f), *out]
        return cls, ["robot", "assemble", str(f), "--out", str(case / "r.png"), "--pieces", "1", "--drawing",
                     "--quiet"]
    if cls == "arguments":
        return cls, hostile_arguments(rng, seeds, case)
    if cls == "scan_sets":
        return cls, [rng.choice(["inspect", "solve"]), str(scan_set(rng, seeds, case)), *out]
    return cls, hostile_paths(rng, seeds, case)


OPTIONS = {
    "generate": ["--rows", "--cols", "--seed", "--per-sheet", "--px", "--noise", "--puzzles", "--cell-mm",
                 "--background", "--picture"],
    "inspect": ["--samples", "--scale-tolerance", "--max-pixels", "--smoothing"],
    "match": ["--samples", "--slack", "--top-k", "--picture", "--scale-tolerance"],
    "solve": ["--rows", "--cols", "--kbest", "--samples", "--loop-closure", "--picture", "--max-pixels"],
    "robot sweep": ["--angles", "--trials", "--seed", "--strategy"],
    "robot assemble": ["--pieces", "--cell-mm", "--seed", "--strategy"],
    "demo": ["--seed"],
    "score": ["--json"],
}


def hostile_arguments(rng: random.Random, seeds: dict, case: Path) -> list[str]:
    cmd = rng.choice(list(OPTIONS))
    argv = cmd.split()
    opts = rng.sample(OPTIONS[cmd], k=min(len(OPTIONS[cmd]), rng.choice([1, 1, 2])))
    for o in opts:
        argv += [o] if o == "--json" else [o, rng.choice(HOSTILE)]
    if cmd == "generate":
        argv += ["--out", str(case / "g"), "--quiet", "--rows", "2", "--cols", "2", "--px", "50"] \
            if not any(o in opts for o in ("--rows", "--cols", "--px")) else ["--out", str(case / "g"), "--quiet"]
    elif cmd in ("inspect", "match", "solve"):
        argv += [seeds["images"][0], "--out", str(case / "o"), "--quiet", "--workers", "1"]
    elif cmd == "robot sweep":
        argv += ["--quiet", "--trials", "1", "--angles", "0"] if "--angles" not in opts and "--trials" not in opts \
            else ["--quiet"]
    elif cmd == "robot assemble":
        argv += [seeds["json"][1], "--out", str(case / "r.png"), "--drawing", "--quiet", "--pieces", "1"] \
            if "--pieces" not in opts else [seeds["json"][1], "--out", str(case / "r.png"), "--drawing", "--quiet"]
    elif cmd == "demo":
        argv += ["--out", str(case / "demo"), "--quiet"]
        argv = argv if any(v in argv for v in ("-1", "nan", "abc", "", " ")) else ["demo", "--seed", "x"]
    elif cmd == "score":
        argv += [seeds["json"][1], seeds["truth"]]
    return argv


def hostile_paths(rng: random.Random, seeds: dict, case: Path) -> list[str]:
    f = case / "afile"
    f.write_text("x")
    odd = os.fsdecode(bytes(case) + b"/\xff\xfe" + b"n" * rng.choice([1, 200]))
    out = rng.choice([str(f / "sub"), "/sys/jigsolve-fuzz", str(f), odd, "/proc/self/x", str(case / ("o" * 300))])
    inp = rng.choice([seeds["images"][0], str(case), "/dev/null", "/nonexistent", str(case / "afile"), "/proc/self/fd",
                      odd, seeds["json"][0]])
    cmd = rng.choice(["inspect", "match", "solve", "generate", "robot"])
    if cmd == "generate":
        return ["generate", "--out", out, "--rows", "2", "--cols", "2", "--px", "50", "--quiet"]
    if cmd == "robot":
        return ["robot", "assemble", rng.choice([inp, seeds["json"][1]]), "--out", out + ".png", "--drawing",
                "--pieces", "1", "--quiet"]
    return [cmd, inp, "--out", out, "--quiet", "--workers", "1"]


# -------------------------------------------------------------- runner -----

def _quiet_worker() -> None:
    """C libraries' own lines (libpng, OpenCV, MuJoCo) go to /dev/null in the workers; Python's are captured."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)


def _alarm(signum, frame):
    raise Hang()


def run_case(arg) -> dict:
    k, cls, argv, timeout = arg
    from jigsolve.cli import main

    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout)
    err = io.StringIO()
    t0 = time.perf_counter()
    cwd = os.getcwd()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(argv)
        verdict = "traceback" if code == 3 else "ok"
    except Hang:
        code, verdict = None, "hang"
    except BaseException as e:  # noqa: BLE001 - an exception that escaped main is what we count
        code, verdict = None, "traceback"
        err.write(f"escaped: {type(e).__name__}: {e}")
    finally:
        signal.alarm(0)
        os.chdir(cwd)
    return {"k": k, "class": cls, "code": code, "verdict": verdict, "seconds": round(time.perf_counter() - t0, 3),
            "argv": argv if verdict != "ok" else None, "stderr": err.getvalue()[-400:] if verdict != "ok" else None}


def run(cases: int, seed: int = 0, workers: int = 2, timeout: int = 120, root: Path = OUT) -> dict:
    """Run ``cases`` fuzz cases; the summary dictionary (the JSON line)."""
    seeds = make_seeds(root / "seeds")
    work = root / "cases"
    shutil.rmtree(work, ignore_errors=True)
    jobs = []
    for k in range(cases):
        cls, argv = make_case(k, seeds, work, seed)
        jobs.append((k, cls, argv, timeout))
    t0 = time.perf_counter()
    # Not multiprocessing.Pool: its daemonic workers could not start the processes a command may start.
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork"), initializer=_quiet_worker) as pool:
        results = []
        for r in pool.map(run_case, jobs, chunksize=4):
            results.append(r)
            if len(results) % 500 == 0:
                print(f"fuzz: {len(results)} of {cases} cases", file=sys.stderr, flush=True)
            if r["k"] % 200 == 199:
                shutil.rmtree(work / f"c{r['k'] - 199}", ignore_errors=True)
    per_class: dict = {}
    for r in results:
        c = per_class.setdefault(r["class"], {"cases": 0, "tracebacks": 0, "hangs": 0, "exit_codes": {}})
        c["cases"] += 1
        c["tracebacks"] += r["verdict"] == "traceback"
        c["hangs"] += r["verdict"] == "hang"
        c["exit_codes"][str(r["code"])] = c["exit_codes"].get(str(r["code"]), 0) + 1
    bad = [r for r in results if r["verdict"] != "ok"]
    return {"cases": cases, "tracebacks": sum(r["verdict"] == "traceback" for r in results),
            "hangs": sum(r["verdict"] == "hang" for r in results), "seconds": round(time.perf_counter() - t0, 1),
            "slowest_s": max((r["seconds"] for r in results), default=0), "per_class": per_class,
            "failures": bad[:20]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=120, help="seconds before a case counts as a hang")
    args = ap.parse_args()
    if not DATA.is_dir():
        raise SystemExit(f"fuzz: the real scans folder {DATA} is missing")
    summary = run(args.cases, args.seed, args.workers, args.timeout)
    for r in summary["failures"]:
        print(f"{r['verdict']}: {r['argv']}\n    {r['stderr']}", file=sys.stderr)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
