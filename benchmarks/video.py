"""The robot's assembly watched (issue 23): a 24-piece puzzle assembled in simulation and rendered as a video.

    .venv/bin/python benchmarks/video.py [--rows 4 --cols 6] [--docs]

A generated puzzle's ground truth is assembled piece by piece by the simulated robot (as `jigsolve robot
assemble`), then rendered frame by frame by MuJoCo's offscreen renderer (EGL) into an MP4 and a GIF in
bench-out/video/ (git-ignored): the simulation's time, each video's rendering time, frames and size.  With
--docs, a still of the last mating goes to docs/img/robot_video.jpg for the README.  Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench-out" / "video"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=4)
    ap.add_argument("--cols", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--docs", action="store_true", help="also write the README's still, docs/img/robot_video.jpg")
    args = ap.parse_args()
    import cv2

    from jigsolve.model import read_solution
    from jigsolve.robot.assembly import assemble_in_simulation
    from jigsolve.robot.video import VideoConfig, render_video
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    OUT.mkdir(parents=True, exist_ok=True)
    make_synth(SynthConfig(cut=CutConfig(args.rows, args.cols), scan=ScanConfig(px=120), seed=args.seed)).write(OUT)
    t = time.perf_counter()
    results, outlines = assemble_in_simulation(read_solution(OUT / "ground_truth.json"), record=True)
    row = {"benchmark": "video", "pieces": len(results), "simulation_s": round(time.perf_counter() - t, 1),
           "verdicts": {v: sum(1 for r in results if (r.verdict.value if r.verdict else "none") == v)
                        for v in ("correct", "incorrect", "undecidable", "none")}}
    videos = {"mp4": (OUT / "assembly.mp4", VideoConfig()), "gif": (OUT / "assembly.gif", VideoConfig(fps=12))}
    for name, (path, cfg) in videos.items():
        t = time.perf_counter()
        info = render_video(results, outlines, path, vcfg=cfg)
        secs = time.perf_counter() - t
        row[name] = {**info, "render_s": round(secs, 1), "ms_per_frame": round(1000 * secs / info["frames"], 1),
                     "mb": round(info["bytes"] / 1e6, 2), "size": [cfg.width + cfg.plot_width, cfg.height]}
        print(f"{name}: {row[name]}", file=sys.stderr)
    if args.docs:   # a still from the last mating, for the README
        video = cv2.VideoCapture(str(OUT / "assembly.mp4"))
        video.set(cv2.CAP_PROP_POS_FRAMES, row["mp4"]["frames"] - 12)
        ok, frame = video.read()
        if ok:
            cv2.imwrite(str(ROOT / "docs" / "img" / "robot_video.jpg"), frame, [cv2.IMWRITE_JPEG_QUALITY, 85])
    print(json.dumps(row))


if __name__ == "__main__":
    main()
