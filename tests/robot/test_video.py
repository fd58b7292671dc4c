"""robot assemble --video: the schedule of frames, the poses they show, and the file written."""

from pathlib import Path

import numpy as np
import pytest

from jigsolve.robot.assembly import MatingResult
from jigsolve.robot.video import VideoConfig, _pose, force_panel, frame_schedule, render_video
from jigsolve.verify import Verdict


def _mating(piece=1, t1=0.4, n=41, verdict=Verdict.CORRECT) -> MatingResult:
    t = np.linspace(0.0, t1, n)
    # P2 comes down from 0.5 mm to the table and turns 0.01 rad as it goes
    yaw = np.linspace(0.0, 0.01, n)
    path = np.c_[t, np.full(n, 0.2), np.zeros(n), np.linspace(0.5, 0.0, n), np.cos(yaw / 2), np.zeros((n, 2)),
                 np.sin(yaw / 2)]
    return MatingResult(piece, 0, 1, 0, verdict, motion=(0.2, 0.0, 0.01), path=path, force=np.c_[t, -np.sin(t * 9)])


def test_each_mating_is_carried_in_simulated_then_held():
    cfg = VideoConfig(fps=20, carry_frames=4, hold_frames=3)
    first = MatingResult(0, 0, 0, None, None)
    frames = frame_schedule([first, _mating()], cfg)
    assert frames[:7] == [(0, -1.0), (0, -0.75), (0, -0.5), (0, -0.25), (0, None), (0, None), (0, None)]
    sim = [w for k, w in frames if k == 1 and w is not None and w >= 0]
    assert len(sim) == 9 and sim[0] == 0.0 and sim[-1] == pytest.approx(0.4)   # 0.4 s at 20 fps, both ends
    assert len(frame_schedule([first, _mating()], VideoConfig(fps=20, speed=0.5, carry_frames=4))) > len(frames)


def test_the_poses_follow_the_simulated_path_mirrored_into_the_world():
    cfg = VideoConfig(carry_mm=30.0)
    r, centre = _mating(), np.array([10.0, 20.0])
    high, _ = _pose(r, -1.0, centre, cfg)
    assert high == pytest.approx([0.0102, -0.020, 0.030])          # carried in from 30 mm over its start
    mid, q = _pose(r, 0.2, centre, cfg)
    assert mid == pytest.approx([0.0102, -0.020, 0.00025], abs=2e-6)  # half way down at half the time
    assert q[3] == pytest.approx(-np.sin(0.005 / 2), abs=1e-4)      # the turn mirrored with the scans' y
    end, q = _pose(r, None, centre, cfg)
    assert end == pytest.approx([0.0102, -0.020, 0.0]) and q[3] == pytest.approx(-np.sin(0.005), abs=1e-6)


def test_the_force_plot_shows_the_force_so_far_and_the_verdict_at_the_end():
    cfg = VideoConfig(plot_width=300, height=240)
    r = _mating()
    start, mid, end = (force_panel(r, w, cfg) for w in (0.0, 0.2, None))
    assert start.shape == (240, 300, 3)
    blue = lambda img: int(((img[..., 2] > 150) & (img[..., 0] < 80)).sum())
    assert blue(start) < blue(mid) < blue(end)
    assert not np.array_equal(end[-40:], mid[-40:])   # the verdict written under the plot


@pytest.mark.slow
def test_a_three_piece_assembly_is_rendered_into_an_mp4_and_a_gif(tmp_path):
    import cv2

    from jigsolve.model import read_solution
    from jigsolve.robot.assembly import assemble_in_simulation
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    make_synth(SynthConfig(cut=CutConfig(2, 2), scan=ScanConfig(px=120, per_sheet=4), seed=1)).write(tmp_path)
    results, outlines = assemble_in_simulation(read_solution(tmp_path / "ground_truth.json"), max_pieces=3,
                                               record=True)
    assert all(r.path is not None and len(r.path) > 10 for r in results[1:])
    cfg = VideoConfig(width=320, height=240, plot_width=200, fps=10)
    info = render_video(results, outlines, tmp_path / "a.mp4", vcfg=cfg)
    assert info["frames"] == len(frame_schedule(results, cfg)) and Path(tmp_path / "a.mp4").stat().st_size > 1000
    video = cv2.VideoCapture(str(tmp_path / "a.mp4"))
    ok, frame = video.read()
    assert ok and frame.shape == (240, 520, 3) and int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == info["frames"]
    assert frame[:, :320].std() > 3   # the scene is rendered, not a blank frame
    gif = render_video(results[:2], outlines, tmp_path / "a.gif", vcfg=cfg)
    assert gif["codec"] == "gif" and (tmp_path / "a.gif").read_bytes()[:3] == b"GIF"
    assert not list(tmp_path.glob(".*part*"))   # no half-written file left
