"""Make the README's figures: simulated scans beside real ones from ../shared/data.

Run from the project's root:  .venv/bin/python docs/figures.py  (and --solved after benchmarks/solve.py --part real;
--robot for the force traces of two simulated matings)
Writes docs/img/real_vs_synthetic.jpg and docs/img/overlays.jpg (small, committed: the README shows them).
"""

from pathlib import Path

import cv2
import numpy as np

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.vision import draw_overlay, extract_pieces, read_image

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
HEIGHT = 520


def _panel(rgb: np.ndarray, label: str) -> np.ndarray:
    h, w = rgb.shape[:2]
    img = cv2.resize(rgb, (round(w * HEIGHT / h), HEIGHT), interpolation=cv2.INTER_AREA)
    img = np.ascontiguousarray(img)
    cv2.rectangle(img, (0, 0), (img.shape[1], 26), (255, 255, 255), -1)
    cv2.putText(img, label, (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def _real(name: str, crop_rows: float = 1.0) -> np.ndarray:
    path = DATA / name
    if not path.exists():
        raise SystemExit(f"{path} is missing: the figures compare with the real scans in ../shared/data")
    img = cv2.imread(str(path))[..., ::-1]
    return img[: int(img.shape[0] * crop_rows)]


def main() -> None:
    back = make_synth(SynthConfig(cut=CutConfig(6, 8), scan=ScanConfig(px=210, per_sheet=9, back=True), seed=1))
    front = make_synth(SynthConfig(cut=CutConfig(6, 8), scan=ScanConfig(px=300, per_sheet=6, background="lightgreen",
                                                                        picture="coffee"), seed=2))
    panels = [
        _panel(_real("toystory-back-48/1.png", 0.6), "real: toystory-back-48/1.png"),
        _panel(back.render_sheet(0), "jigsolve generate --back --px 210"),
        _panel(_real("starwars-48-green/01.png"), "real: starwars-48-green/01.png"),
        _panel(front.render_sheet(0), "--background lightgreen --picture coffee"),
    ]
    gap = np.full((HEIGHT, 8, 3), 255, np.uint8)
    row = np.hstack([x for p in panels for x in (p, gap)][:-1])
    _write(row, "real_vs_synthetic.jpg")

    # Vision overlays on real scans: sides flat blue, tab red, blank green; corners magenta.
    panels = []
    for name, crop in [("toystory-48/2.png", 0.42), ("horses-numbered-104/1.png", 0.5),
                       ("tart-324/01.jpg", 0.35), ("blue-9-300dpi/pieces_300dpi.jpg", 0.38)]:
        path = DATA / name
        if not path.exists():
            raise SystemExit(f"{path} is missing: the figures use the real scans in ../shared/data")
        res = extract_pieces([str(path)])
        img = draw_overlay(read_image(str(path)), list(res.solution.pieces), list(res.solution.rejected),
                           max_side=10 ** 6)
        h, w = img.shape[:2]
        side = int(min(h, w) * crop / 0.5 * 0.5) if "blue-9" not in name else int(min(h, w) * crop)
        panels.append(_panel(img[: int(h * crop) if "blue-9" not in name else side,
                                 : w if "blue-9" not in name else side], f"jigsolve inspect {name.split('/')[0]}"))
    row = np.hstack([x for p in panels for x in (p, gap)][:-1])
    _write(row, "overlays.jpg")


def _write(rgb: np.ndarray, name: str) -> None:
    out = ROOT / "docs" / "img" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 82])
    print(f"wrote {out} ({out.stat().st_size // 1024} KiB)")


if __name__ == "__main__" and len(__import__("sys").argv) == 1:
    main()


def solved_figure() -> None:
    """docs/img/solved.jpg from the outputs of `benchmarks/solve.py --part real` (bench-out/solve/)."""
    out = ROOT / "bench-out" / "solve"
    panels = []
    for name, label in [("real_horses-numbered-104", "horses-numbered-104 (backs, numbered in order)"),
                        ("real_starwars-48", "starwars-48"), ("real_bluesclues-24_puzzle1_2.jpg", "bluesclues-24"),
                        ("real_toystory-48", "toystory-48"), ("real_toystory-back-48",
                                                              "toystory-back-48 (33 of 48 present)")]:
        path = out / name / "solution.png"
        if not path.exists():
            raise SystemExit(f"{path} is missing: run benchmarks/solve.py --part real first")
        panels.append(_panel(cv2.imread(str(path))[..., ::-1], label))
    gap = np.full((HEIGHT, 8, 3), 255, np.uint8)
    _write(np.hstack([x for p in panels for x in (p, gap)][:-1]), "solved.jpg")


if __name__ == "__main__" and len(__import__("sys").argv) > 1 and __import__("sys").argv[1] == "--solved":
    solved_figure()


def robot_figure() -> None:
    """docs/img/robot_traces.png: force traces of a blocked-then-searched mating and of a wrong one (Fig. 13)."""
    from shapely.geometry import Polygon

    from jigsolve.robot.controllers import search_mating
    from jigsolve.robot.experiments import SweepConfig, mating_pair
    from jigsolve.robot.plot import plot_traces
    from jigsolve.synth.cut import Cut

    fixed, moving = mating_pair(SweepConfig())
    ok = search_mating(fixed, moving, (0.3, -0.2, 2.0), seed=1)
    other = Cut(CutConfig(2, 2), np.random.default_rng(SweepConfig().cut_seed)).piece_outline(1, 0, 60) * 25.0
    other = other - Polygon(other).centroid.coords[0] + Polygon(moving).centroid.coords[0]
    bad = search_mating(fixed, other, (0.1, 0.1, 0.5), seed=2)
    a = plot_traces(ok.trace, title=f"true mating, robot error 0.36 mm and 2 deg: {ok.verdict.value} after "
                    f"{ok.slides} transition slides")
    b = plot_traces(bad.trace, title=f"wrong piece: {bad.verdict.value} after {bad.slides} slides")
    out = ROOT / "docs" / "img" / "robot_traces.png"
    cv2.imwrite(str(out), np.hstack([a, np.full((a.shape[0], 10, 3), 255, np.uint8), b]))
    print(f"wrote {out} ({out.stat().st_size // 1024} KiB)")


if __name__ == "__main__" and len(__import__("sys").argv) > 1 and __import__("sys").argv[1] == "--robot":
    robot_figure()
