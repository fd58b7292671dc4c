import json
import subprocess
import sys

import pytest

from jigsolve.cli import main

SMALL = ["--rows", "2", "--cols", "3", "--px", "60", "--quiet"]


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, needle", [
    (["generate", "--rows", "0"], "--rows must be between 1 and 1000, got 0"),
    (["generate", "--px", "10"], "px must be between"),
    (["generate", "--per-sheet", "0"], "per-sheet"),
    (["generate", "--background", "mauve"], "unknown colour"),
    (["generate", "--rows", "x"], "--rows must be a whole number"),
    (["score", "missing.json", "other.json"], "missing.json: no such file"),
    (["nonsense"], "invalid choice"),
    (["robot", "sweep", "--angles", "x"], "--angles must be comma-separated degrees"),
    (["solve", "nowhere", "--rows", "4"], "give both --rows and --cols"),
    (["solve", "nowhere", "--rows", "1", "--cols", "5"], "--rows must be between 2 and 1000, got 1"),
    (["solve", "nowhere", "--kbest", "0"], "--kbest must be between 1 and"),
    (["solve", "nowhere", "--scale-tolerance", "-1"], "--scale-tolerance must be between 0 and 1"),
    (["robot", "sweep", "--angles", "90"], "between 0 and 45"),
    (["robot", "sweep", "--trials", "0"], "--trials must be between 1 and"),
])
def test_bad_arguments_give_one_line_and_exit_2(capsys, argv, needle):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1


def test_output_folder_that_is_a_file(capsys, tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep me")
    code, _, err = _run(capsys, "generate", "--out", str(f), *SMALL)
    assert code == 2 and "is a file" in err and len(err.strip().splitlines()) == 1
    assert f.read_text() == "keep me"


def test_generate_never_overwrites_silently(capsys, tmp_path):
    out = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(out), *SMALL)[0] == 0
    assert sorted(p.name for p in out.iterdir()) == ["cut.svg", "ground_truth.json", "scan_001.png"]
    code, _, err = _run(capsys, "generate", "--out", str(out), *SMALL)
    assert code == 2 and "--force" in err
    assert _run(capsys, "generate", "--out", str(out), "--force", *SMALL)[0] == 0
    (out / "notes.txt").write_text("mine")
    code, _, err = _run(capsys, "generate", "--out", str(out), "--force", *SMALL)
    assert code == 2 and "notes.txt" in err
    assert (out / "notes.txt").read_text() == "mine"


def test_generate_refuses_a_shadow_longer_than_a_quarter_piece(capsys, tmp_path):
    code, _, err = _run(capsys, "generate", "--out", str(tmp_path / "s"), "--px", "100", "--shadow", "30")
    assert code == 2 and "shadow must be 0 to a quarter of a piece (25 px)" in err
    assert not (tmp_path / "s").exists()


def test_generate_then_score_json(capsys, tmp_path):
    out = tmp_path / "set"
    code, text, _ = _run(capsys, "generate", "--out", str(out), "--per-sheet", "4", *SMALL)
    assert code == 0 and "6 pieces" in text and "2 scans" in text
    truth = str(out / "ground_truth.json")
    code, text, _ = _run(capsys, "score", truth, truth, "--json")
    d = json.loads(text)
    assert code == 0
    assert {"neighbour_accuracy", "direct_accuracy", "perfect", "placed", "unplaced"} <= d.keys()
    assert d["neighbour_accuracy"] == 1.0 and d["perfect"] is True and d["placed"] == 6


@pytest.mark.slow
def test_demo_generates_and_solves_the_papers_104_pieces(capsys, tmp_path):
    out = tmp_path / "demo"
    code, text, _ = _run(capsys, "demo", "--out", str(out), "--quiet")
    assert code == 0 and "104" in text and "perfect: yes" in text
    assert len(json.loads((out / "scans" / "ground_truth.json").read_text())["pieces"]) == 104
    assert (out / "solved" / "solution.png").is_file() and (out / "solved" / "report.html").is_file()
    assert _run(capsys, "demo", "--out", str(out), "--quiet")[0] == 0  # the demo replaces its own output


@pytest.mark.slow
def test_console_script_help():
    res = subprocess.run([sys.executable, "-m", "jigsolve.cli", "generate", "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "--per-sheet" in res.stdout and "--similar" in res.stdout


def test_inspect_writes_pieces_and_overlays(capsys, tmp_path):
    scans = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(scans), "--rows", "2", "--cols", "3", "--px", "120", "--quiet")[0] == 0
    (tmp_path / "broken.jpg").write_bytes(b"\xff\xd8 not really")
    out = tmp_path / "found"
    code, text, err = _run(capsys, "inspect", str(scans), str(tmp_path / "broken.jpg"), "--out", str(out), "--quiet")
    assert code == 1 and "broken.jpg: not a readable image" in err  # the other inputs are still processed
    assert "6 pieces (4 corner, 2 edge, 0 interior)" in text
    d = json.loads((out / "pieces.json").read_text())
    assert d["format"] == "jigsolve-solution/1" and len(d["pieces"]) == 6 and d["rejected"] == []
    assert all(len(p["side_points"][0]) == 64 for p in d["pieces"])
    assert sorted(p.name for p in out.iterdir()) == ["overlay_001_scan_001.jpg", "pieces.json"]
    code, _, err = _run(capsys, "inspect", str(scans), "--out", str(out), "--quiet")
    assert code == 2 and "--force" in err


def test_inspect_without_usable_input(capsys, tmp_path):
    code, _, err = _run(capsys, "inspect", str(tmp_path / "nothing.png"), "--out", str(tmp_path / "o"))
    assert code == 2 and "nothing.png: no such file" in err and len(err.strip().splitlines()) == 1


def test_match_from_scans_and_from_pieces_json(capsys, tmp_path):
    scans = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(scans), "--rows", "3", "--cols", "3", "--px", "120", "--quiet")[0] == 0
    code, text, _ = _run(capsys, "match", str(scans), "--out", str(tmp_path / "m"), "--quiet", "--workers", "1")
    assert code == 0 and "9 pieces" in text
    d = json.loads((tmp_path / "m" / "candidates.json").read_text())
    # 12 inner cuts, two sides each
    assert d["format"] == "jigsolve-candidates/1" and len(d["sides"]) == 24 and d["pairs"]
    # a plain card: the picture cue is checked and left out, with the reason; the side colours travel in pieces.json
    assert "picture cue not used (the colours do not tell" in text
    assert all(len(p["side_colours"]) == 4 for p in json.loads((tmp_path / "m" / "pieces.json").read_text())["pieces"])
    code, text, _ = _run(capsys, "match", str(tmp_path / "m" / "pieces.json"), "--out", str(tmp_path / "m2"),
                         "--quiet", "--picture", "off")
    assert code == 0 and "picture cue not used (off)" in text
    again = json.loads((tmp_path / "m2" / "candidates.json").read_text())["pairs"]
    # pieces.json keeps side points to 1/1000 px, so scores agree closely, pairs exactly
    assert [(p["tab"], p["blank"]) for p in again] == [(p["tab"], p["blank"]) for p in d["pairs"]]
    assert max(abs(p["score"] - q["score"]) for p, q in zip(again, d["pairs"])) < 1e-4
    code, _, err = _run(capsys, "match", str(tmp_path / "nope.json"), "--out", str(tmp_path / "m3"))
    assert code == 2 and "nope.json: no such file" in err


@pytest.mark.slow
def test_solve_writes_every_output_and_exit_codes(capsys, tmp_path):
    scans = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(scans), "--rows", "3", "--cols", "4", "--px", "130",
                "--per-sheet", "6", "--quiet")[0] == 0
    out = tmp_path / "solved"
    code, text, err = _run(capsys, "solve", str(scans), "--out", str(out), "--quiet")
    assert code == 0 and "complete" in text
    names = sorted(p.name for p in out.iterdir())
    for want in ("solution.json", "solution.png", "report.html", "guide.html", "assembly_map_001_scan_001.jpg",
                 "assembly_map_002_scan_002.jpg"):
        assert want in names
    code, text, _ = _run(capsys, "score", str(out / "solution.json"), str(scans / "ground_truth.json"), "--json")
    assert json.loads(text)["perfect"] is True
    # a photo with no pieces beside the scans: said on the terminal and in the report, the rest solved
    import cv2
    import numpy as np
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((60, 60, 3), 255, np.uint8))
    code, text, err = _run(capsys, "solve", str(scans), str(blank), "--out", str(tmp_path / "more"), "--quiet")
    assert code == 0 and f"{blank}: no pieces found" in err
    assert "no pieces found" in (tmp_path / "more" / "report.html").read_text()
    # one scan missing: half the pieces, a partial result
    (scans / "scan_002.png").unlink()
    code, _, err = _run(capsys, "solve", str(scans), "--out", str(tmp_path / "half"), "--quiet")
    assert code in (1, 2) and err
    # nothing to assemble
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros((50, 50, 3), np.uint8))
    code, _, err = _run(capsys, "solve", str(empty), "--out", str(tmp_path / "none"), "--quiet")
    assert code == 2 and "nothing to assemble" in err


@pytest.mark.slow
def test_solve_without_a_frame(capsys, tmp_path):
    scans = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(scans), "--rows", "3", "--cols", "4", "--px", "130",
                "--per-sheet", "6", "--quiet")[0] == 0
    out = tmp_path / "free"
    code, text, err = _run(capsys, "solve", str(scans), "--out", str(out), "--no-frame", "--quiet")
    assert code == 0 and ("in a 3 x 4 grid (complete)" in text or "in a 4 x 3 grid (complete)" in text), text
    assert "assembled without a frame (as asked)" in err
    code, text, _ = _run(capsys, "score", str(out / "solution.json"), str(scans / "ground_truth.json"))
    assert "perfect: yes" in text and "adjacencies: 17 of 17 true ones found, 0 of 17 made wrong" in text
    # the first scan alone: no frame can be built, so its pieces come out as clusters
    (scans / "scan_002.png").unlink()
    out = tmp_path / "part"
    code, text, err = _run(capsys, "solve", str(scans), "--out", str(out), "--quiet")
    sol = json.loads((out / "solution.json").read_text())
    assert code == 1 and "assembled without a frame (need 4 corner pieces" in err
    assert sol["stats"]["assembly"]["frame_free"]["clusters"] == [len(p["placements"]) for p in sol["puzzles"]]
    assert "assembled without a frame" in (out / "report.html").read_text()
    assert (out / "solution.png").exists() and (out / "assembly_map_001_scan_001.jpg").exists()
    code, text, _ = _run(capsys, "score", str(out / "solution.json"), str(scans / "ground_truth.json"), "--json")
    assert json.loads(text)["adjacencies"]["wrong"] == 0


@pytest.mark.slow
def test_robot_sweep_json(capsys):
    code, out, err = _run(capsys, "robot", "sweep", "--angles", "0,4", "--trials", "2", "--json")
    assert code == 0
    assert json.loads(out) == {"0": 1.0, "4": 0.0}   # 4 degrees is past the geometric bound of this pair


@pytest.mark.slow
def test_robot_assemble_a_solution_and_bad_inputs(capsys, tmp_path):
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    make_synth(SynthConfig(cut=CutConfig(2, 2), scan=ScanConfig(px=120, per_sheet=4), seed=1)).write(tmp_path)
    out = tmp_path / "robot.png"
    code, text, err = _run(capsys, "robot", "assemble", str(tmp_path / "ground_truth.json"), "--out", str(out),
                           "--quiet")
    assert code == 0 and out.exists() and "'correct': 3" in text
    code, _, err = _run(capsys, "robot", "assemble", str(tmp_path / "ground_truth.json"), "--out", str(out))
    assert code == 2 and "pass --force" in err                      # nothing overwritten silently
    code, _, err = _run(capsys, "robot", "assemble", str(tmp_path / "nope.json"), "--out", str(tmp_path / "a.png"))
    assert code == 2 and "nope.json" in err
    code, _, err = _run(capsys, "robot", "assemble", str(tmp_path / "ground_truth.json"), "--out", "x.jpg")
    assert code == 2 and ".png" in err
    (tmp_path / "old.mp4").write_bytes(b"a video made before")
    for bad, why in (("v.avi", ".mp4 or .gif"), (str(tmp_path / "old.mp4"), "pass --force"),
                     (str(tmp_path / "no" / "v.mp4"), "does not")):
        code, _, err = _run(capsys, "robot", "assemble", str(tmp_path / "ground_truth.json"), "--out",
                            str(tmp_path / "new.png"), "--video", bad)
        assert code == 2 and why in err and len(err.strip().splitlines()) == 1
    assert (tmp_path / "old.mp4").read_bytes() == b"a video made before" and not (tmp_path / "new.png").exists()


@pytest.mark.slow
def test_solve_on_a_dask_cluster_gives_the_local_solution(capsys, tmp_path):
    distributed = pytest.importorskip("distributed")
    scans = tmp_path / "set"
    assert _run(capsys, "generate", "--out", str(scans), "--rows", "3", "--cols", "4", "--px", "130",
                "--per-sheet", "6", "--quiet")[0] == 0
    assert _run(capsys, "solve", str(scans), "--out", str(tmp_path / "local"), "--quiet")[0] == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        code, text, _ = _run(capsys, "solve", str(scans), "--out", str(tmp_path / "dask"), "--quiet", "--dask",
                             cluster.scheduler_address)
    assert code == 0 and "complete" in text
    here, there = (json.loads((tmp_path / d / "solution.json").read_text()) for d in ("local", "dask"))
    assert here["puzzles"] == there["puzzles"] and here["pieces"] == there["pieces"]


def test_the_picture_line_says_where_the_colours_were_read():
    from jigsolve.cli import _picture_line

    deep = {"evident_matings": 10, "colour_depths_px": [8.0, 16.0], "mutual_by_depth": {"near": 0.4265, "deep": 0.49}}
    line = _picture_line(deep)
    assert "10 sides have a clear mutual best mate" in line
    assert "the colours read 8 and 16 px in, where 49% of the sides have a mutual best mate against 43%" in line
    near = {"evident_matings": 10, "colour_depths_px": "as sampled", "mutual_by_depth": {"near": 0.5, "deep": 0.4}}
    assert "px in" not in _picture_line(near) and _picture_line({}) == "asked for"
