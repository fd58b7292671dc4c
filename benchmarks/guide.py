"""The assembly guide (issue 23): guide.html of real and generated puzzles, opened in headless Chromium.

    .venv/bin/python benchmarks/guide.py [--cases toystory-48,tart-324,demo-104]

Each case is solved (as `jigsolve solve` does, in process), every output written into bench-out/guide/CASE/
(git-ignored; the time and the folder's size are reported), and the guide written once more on its own to time
it.  The page is then loaded from its file in
headless Chromium (Debian's chromium and chromium-driver, with selenium): the time to first contentful paint and
to the load event, and one tap on a piece of the first scan, which must light its cell.  The goal is a page under
10 MB for 324 pieces.  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
OUT = ROOT / "bench-out" / "guide"
CASES = {"toystory-48": ("toystory-48", {}), "tart-324": ("tart-324", {"rows": 18, "cols": 18}),
         "demo-104": (None, {})}


def _inputs(name: str) -> list[str]:
    folder, _ = CASES[name]
    if folder is None:   # the demo's puzzle: `jigsolve demo` generates it so
        from jigsolve.synth import CutConfig, SynthConfig, make_synth

        scans = OUT / name / "scans"
        shutil.rmtree(scans, ignore_errors=True)
        make_synth(SynthConfig(cut=CutConfig(rows=8, cols=13), seed=0)).write(scans)
        return [str(scans)]
    if not (DATA / folder).is_dir():
        sys.exit(f"benchmarks/guide.py: the real scans folder {DATA / folder} is missing")
    return [str(DATA / folder)]


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, driver = shutil.which("chromium") or shutil.which("chromium-browser"), shutil.which("chromedriver")
    if not (chromium and driver):
        sys.exit("benchmarks/guide.py: needs Debian's chromium and chromium-driver (make browser installs them)")
    opts = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,900"):
        opts.add_argument(arg)
    opts.binary_location = chromium
    return webdriver.Chrome(service=Service(driver), options=opts)


def open_page(page: Path) -> dict:
    """Load the page in a fresh headless Chromium; its paint and load times, and whether a tap lights a cell."""
    browser = _browser()
    try:
        browser.get(page.resolve().as_uri())
        paint = browser.execute_script(
            "const e = performance.getEntriesByName('first-contentful-paint')[0]; return e ? e.startTime : null")
        load = browser.execute_script("const n = performance.getEntriesByType('navigation')[0]; "
                                      "return n ? n.loadEventEnd : null")
        lit = None
        polys = browser.find_elements("css selector", "#scan-0 polygon:not(.unplaced)")
        if polys:
            polys[0].click()
            lit = len(browser.find_elements("css selector", "[id^=sol-] polygon.lit")) == 1
        return {"first_paint_ms": round(paint, 1) if paint else None, "load_ms": round(load, 1) if load else None,
                "tap_lights_cell": lit}
    finally:
        browser.quit()


def run_case(name: str) -> dict:
    from jigsolve import api
    from jigsolve.outputs import save_solve, write_guide
    from jigsolve.vision import read_image

    inputs = _inputs(name)
    t = time.perf_counter()
    result = api.solve(inputs, **CASES[name][1])
    solve_s = time.perf_counter() - t
    out = OUT / name / "solved"
    t = time.perf_counter()
    save_solve(result, out, force=True)
    write_s = time.perf_counter() - t
    images = {src: read_image(src) for src in result.sources}
    t = time.perf_counter()
    write_guide(result, out, images)
    guide_s = time.perf_counter() - t
    page = out / "guide.html"
    placed = sum(len(pz.placements) for pz in result.solution.puzzles)
    return {"case": name, "pieces": len(result.solution.pieces), "placed": placed, "complete": result.complete,
            "scans": len(result.sources), "solve_s": round(solve_s, 2), "write_s": round(write_s, 2),
            "folder_mb": round(sum(f.stat().st_size for f in out.iterdir()) / 1e6, 1), "guide_s": round(guide_s, 2),
            "page_mb": round(page.stat().st_size / 1e6, 2), **open_page(page)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated, of: " + ", ".join(CASES))
    args = ap.parse_args()
    names = [c for c in args.cases.split(",") if c]
    unknown = [c for c in names if c not in CASES]
    if unknown:
        sys.exit(f"benchmarks/guide.py: unknown case {unknown[0]!r}; choose from {', '.join(CASES)}")
    rows = []
    for name in names:
        rows.append(run_case(name))
        print(f"{name}: {rows[-1]}", file=sys.stderr)
    big = [r for r in rows if r["pieces"] >= 300]
    print(json.dumps({"benchmark": "guide", "cases": rows,
                      "goal_under_10mb_for_324": all(r["page_mb"] < 10 for r in big) if big else None}))


if __name__ == "__main__":
    main()
