"""What a hostile user can do to every command: one line and the right exit code, nothing lost, nothing claimed."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jigsolve import cli
from jigsolve.cli import main

SMALL = ["--rows", "2", "--cols", "3", "--px", "60", "--quiet"]


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A generated 2 x 3 puzzle and its solution."""
    root = tmp_path_factory.mktemp("solved")
    assert main(["generate", "--out", str(root / "scans"), *SMALL]) == 0
    assert main(["solve", str(root / "scans"), "--out", str(root / "out"), "--quiet", "--workers", "1"]) == 0
    return root


# ------------------------------------------------------------ arguments -----

@pytest.mark.parametrize("argv, names", [
    (["generate", "--seed", "-1"], "--seed"),
    (["demo", "--seed", "-1"], "--seed"),
    (["robot", "sweep", "--seed", "-1"], "--seed"),
    (["generate", "--noise", "nan"], "--noise"),
    (["generate", "--noise", "1e9"], "--noise"),
    (["generate", "--cell-mm", "nan"], "--cell-mm"),
    (["generate", "--cell-mm", "inf"], "--cell-mm"),
    (["generate", "--cell-mm", "0"], "--cell-mm"),
    (["generate", "--px", "inf"], "--px"),
    (["generate", "--rows", "2000", "--cols", "2000"], "--rows"),
    (["generate", "--rows", "500", "--cols", "500"], "20000"),
    (["generate", "--px", "2000"], "megapixels"),
    (["generate", "--workers", "0"], "--workers"),
    (["inspect", "x", "--samples", "0"], "--samples"),
    (["inspect", "x", "--samples", "-5"], "--samples"),
    (["inspect", "x", "--max-pixels", "nan"], "--max-pixels"),
    (["match", "x", "--top-k", "-3"], "--top-k"),
    (["match", "x", "--slack", "-1"], "--slack"),
    (["solve", "x", "--rows", "300000", "--cols", "3"], "--rows"),
    (["solve", "x", "--scale-tolerance", "nan"], "--scale-tolerance"),
    (["robot", "sweep", "--angles", "nan"], "--angles"),
    (["robot", "sweep", "--angles", "1,inf"], "--angles"),
    (["robot", "assemble", "s.json", "--cell-mm", "-25"], "--cell-mm"),
    (["robot", "assemble", "s.json", "--cell-mm", "nan"], "--cell-mm"),
])
def test_every_numeric_option_is_checked_when_parsed(capsys, tmp_path, argv, names):
    os.chdir(tmp_path)
    code, _, err = _run(capsys, *argv)
    assert code == 2
    assert names in _one_line(err)
    assert not any(tmp_path.iterdir())   # nothing written


def test_a_grid_far_larger_than_the_pieces_is_refused_before_assembly(capsys, solved, tmp_path):
    code, _, err = _run(capsys, "solve", solved / "scans", "--out", tmp_path / "o", "--rows", "300", "--cols", "300",
                        "--quiet")
    assert code == 2 and "90000 cells for the 6 pieces" in _one_line(err)
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------- error path -----

def test_an_internal_error_is_one_line_with_the_saved_traceback(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(cli, "cmd_score", lambda args: 1 / 0)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    code, _, err = _run(capsys, "score", "a.json", "b.json")
    line = _one_line(err)
    assert code == 3 and "internal error (ZeroDivisionError" in line and "--debug" in line
    saved = list(tmp_path.glob("jigsolve-error-*.txt"))
    assert len(saved) == 1 and "ZeroDivisionError" in saved[0].read_text()
    code, _, err = _run(capsys, "score", "a.json", "b.json", "--debug")
    assert code == 3 and "Traceback" in err


def test_ctrl_c_is_one_line_and_exit_130(capsys, monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "cmd_score", interrupted)
    code, _, err = _run(capsys, "score", "a.json", "b.json")
    assert code == 130 and "interrupted" in _one_line(err)


def test_a_closed_pipe_ends_quietly(monkeypatch, solved):
    class Closed:
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

        def fileno(self):
            raise OSError("no descriptor")

    truth = str(solved / "scans" / "ground_truth.json")
    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["score", truth, truth, "--json"]) == 141


def test_a_full_disk_on_stdout_is_one_line(solved):
    truth = solved / "scans" / "ground_truth.json"
    with open("/dev/full", "w") as full:
        res = subprocess.run([sys.executable, "-m", "jigsolve.cli", "score", str(truth), str(truth), "--json"],
                             stdout=full, stderr=subprocess.PIPE, text=True, cwd=solved / "scans")
    assert res.returncode == 2 and "No space left" in _one_line(res.stderr)


# ------------------------------------------------------- output folders -----

@pytest.mark.parametrize("command", ["generate", "inspect", "match", "solve"])
def test_out_under_a_file_or_read_only_is_refused_by_name(capsys, solved, tmp_path, command):
    f = tmp_path / "afile"
    f.write_text("keep")
    inputs = [] if command == "generate" else [solved / "scans"]
    extra = SMALL if command == "generate" else ["--quiet"]
    for out, needle in ((f / "sub", "is a file"), (Path("/sys/jigsolve-test"), "Operation not permitted")):
        code, _, err = _run(capsys, command, *inputs, "--out", out, *extra)
        assert code == 2 and needle in _one_line(err) and str(out) in err
    assert f.read_text() == "keep"


def test_solve_with_a_bad_input_keeps_the_earlier_results(capsys, solved, tmp_path):
    out = tmp_path / "out"
    assert _run(capsys, "solve", solved / "scans", "--out", out, "--quiet")[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, _, err = _run(capsys, "solve", tmp_path / "nowhere", "--out", out, "--force", "--quiet")
    assert code == 2 and "no such file" in _one_line(err)
    code, _, err = _run(capsys, "solve", solved / "scans", "--out", out, "--force", "--kbest", "0", "--quiet")
    assert code == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_an_interrupted_solve_leaves_the_earlier_results_whole(capsys, monkeypatch, solved, tmp_path):
    out = tmp_path / "out"
    assert _run(capsys, "solve", solved / "scans", "--out", out, "--quiet")[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import jigsolve.outputs as outputs
    real = outputs.write_solve

    def killed_after_the_solution(result, stage):
        real(result, stage)
        (stage / "report.html").unlink()
        raise KeyboardInterrupt   # Ctrl-C after solution.json, before the report
    monkeypatch.setattr(outputs, "write_solve", killed_after_the_solution)
    code, _, err = _run(capsys, "solve", solved / "scans", "--out", out, "--force", "--quiet")
    assert code == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before   # no staging folder left either
    monkeypatch.undo()
    code, _, err = _run(capsys, "solve", solved / "scans", "--out", tmp_path / "fresh", "--quiet")
    assert code == 0


def test_match_never_deletes_its_own_input(capsys, solved, tmp_path):
    out = tmp_path / "m"
    assert _run(capsys, "match", solved / "scans", "--out", out, "--quiet")[0] == 0
    code, text, err = _run(capsys, "match", out / "pieces.json", "--out", out, "--force", "--quiet")
    assert code == 0, err
    assert (out / "pieces.json").is_file() and (out / "candidates.json").is_file()


def test_robot_assemble_claims_no_picture_it_did_not_write(capsys, solved, tmp_path):
    sol = solved / "out" / "solution.json"
    (tmp_path / "d.png").mkdir()
    for out, needle in ((tmp_path / "d.png", "is a folder"), (tmp_path / "no" / "r.png", "does not exist"),
                        (Path("/sys/r.png"), "/sys/r.png")):
        code, text, err = _run(capsys, "robot", "assemble", sol, "--out", out, "--pieces", "1", "--quiet",
                               "--drawing", "--force")
        assert code == 2 and "wrote" not in text and needle in _one_line(err)


# ---------------------------------------------------------- JSON inputs -----

def _truth(solved) -> dict:
    return json.loads((solved / "scans" / "ground_truth.json").read_text())


def _broken(doc: dict, how: str):
    d = json.loads(json.dumps(doc))
    p = d["pieces"][0]
    if how == "nested":
        return "[" * 100_000 + "]" * 100_000
    if how == "dict_for_list":
        d["pieces"] = {"a": 1}
    elif how == "nan_id":
        p["id"] = float("nan")
    elif how == "inf_centroid":
        p["centroid"] = [float("inf"), 0]
    elif how == "one_coordinate":
        p["centroid"] = [1.0]
    elif how == "piece_px_string":
        d["stats"]["piece_px"] = "big"
    elif how == "piece_px_null":
        d["stats"]["piece_px"] = None
    elif how == "huge_number":
        return json.dumps(d).replace('"rows": ', '"rows": ' + "9" * 5000 + ", \"r\": ", 1)
    elif how == "duplicate_id":
        d["pieces"][1]["id"] = p["id"]
    elif how == "two_in_a_cell":
        pl = d["puzzles"][0]["placements"]
        pl[1]["row"], pl[1]["col"] = pl[0]["row"], pl[0]["col"]
    elif how == "unknown_piece":
        d["puzzles"][0]["placements"][0]["piece"] = 999
    elif how == "outside_grid":
        d["puzzles"][0]["placements"][0]["row"] = 50
    elif how == "transform_short":
        d["puzzles"][0]["placements"][0]["transform"] = [[1, 0], [0, 1]]
    elif how == "not_utf8":
        return b"\xff\xfe{"
    return json.dumps(d)


@pytest.mark.parametrize("how", ["nested", "dict_for_list", "nan_id", "inf_centroid", "one_coordinate",
                                 "piece_px_string", "piece_px_null", "huge_number", "duplicate_id", "two_in_a_cell",
                                 "unknown_piece", "outside_grid", "transform_short", "not_utf8"])
@pytest.mark.parametrize("command", ["score", "match", "robot"])
def test_bad_json_is_one_line_naming_the_file(capsys, solved, tmp_path, how, command):
    bad = tmp_path / "bad.json"
    text = _broken(_truth(solved), how)
    bad.write_bytes(text if isinstance(text, bytes) else text.encode())
    argv = {"score": ["score", bad, solved / "scans" / "ground_truth.json"],
            "match": ["match", bad, "--out", tmp_path / "m", "--quiet"],
            "robot": ["robot", "assemble", bad, "--out", tmp_path / "r.png", "--quiet", "--drawing"]}[command]
    code, _, err = _run(capsys, *argv)
    assert code == 2 and str(bad) in _one_line(err)


def test_a_truth_without_puzzles_is_not_scored_perfect(capsys, solved, tmp_path):
    d = _truth(solved)
    d["puzzles"] = []
    t = tmp_path / "t.json"
    t.write_text(json.dumps(d))
    code, text, err = _run(capsys, "score", solved / "out" / "solution.json", t)
    assert code == 2 and "perfect" not in text and "no puzzle" in _one_line(err)


# --------------------------------------------------------------- inputs -----

def test_a_folder_of_unreadable_files_is_exit_2_naming_them(capsys, tmp_path):
    d = tmp_path / "scans"
    d.mkdir()
    for k in range(2):
        (d / f"bad{k}.png").write_bytes(b"not an image")
    for command in ("inspect", "solve"):
        code, _, err = _run(capsys, command, d, "--out", tmp_path / command, "--quiet")
        line = _one_line(err)
        assert code == 2 and "bad0.png" in line and "bad1.png" in line
        assert not (tmp_path / command).exists()


def test_an_unreadable_file_among_good_ones_is_named_and_the_rest_used(capsys, monkeypatch, solved, tmp_path):
    d = tmp_path / "scans"
    d.mkdir()
    (d / "scan_001.png").write_bytes((solved / "scans" / "scan_001.png").read_bytes())
    (d / "locked.png").write_bytes(b"x")
    real = Path.read_bytes

    def read_bytes(self):
        if self.name == "locked.png":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self)
    monkeypatch.setattr(Path, "read_bytes", read_bytes)
    code, text, err = _run(capsys, "inspect", d, "--out", tmp_path / "i", "--quiet", "--workers", "1")
    assert code == 1 and "locked.png: cannot be read (Permission denied)" in err and "6 pieces" in text


def test_the_same_scan_twice_is_noticed(capsys, solved, tmp_path):
    d = tmp_path / "scans"
    d.mkdir()
    data = (solved / "scans" / "scan_001.png").read_bytes()
    (d / "a.png").write_bytes(data)
    (d / "b.png").write_bytes(data)
    code, text, err = _run(capsys, "inspect", d, "--out", tmp_path / "i", "--quiet")
    assert code == 0 and "b.png: the same image as" in err and text.startswith("6 pieces")


def test_an_image_too_large_is_refused_from_its_header(capsys, tmp_path):
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 40000, 40000, 8, 2, 0, 0, 0)) \
        + chunk(b"IDAT", zlib.compress(b"\0" * 100)) + chunk(b"IEND", b"")
    f = tmp_path / "huge.png"
    f.write_bytes(png)
    code, _, err = _run(capsys, "inspect", f, "--out", tmp_path / "i", "--quiet")
    assert code == 2 and "huge.png: 40000 x 40000 = 1600 megapixels, over the limit of 150" in _one_line(err)


def test_every_image_mode_that_decodes_gives_the_same_pieces(capsys, solved, tmp_path):
    from PIL import Image

    rgb = np.asarray(Image.open(solved / "scans" / "scan_001.png").convert("RGB"))
    d = tmp_path / "modes"
    d.mkdir()
    Image.fromarray(rgb).convert("L").save(d / "grey.png")
    Image.fromarray(rgb).convert("RGBA").save(d / "rgba.png")
    Image.fromarray(rgb).convert("P", palette=Image.Palette.ADAPTIVE).save(d / "palette.png")
    Image.fromarray(rgb).convert("CMYK").save(d / "cmyk.jpg", quality=95)
    Image.fromarray(rgb).save(d / "lzw.tiff", compression="tiff_lzw")
    import cv2
    cv2.imwrite(str(d / "deep.png"), (rgb[..., ::-1].astype(np.uint16) * 257))
    for f in sorted(d.iterdir()):
        code, text, err = _run(capsys, "inspect", f, "--out", tmp_path / f.stem, "--quiet")
        assert code == 0 and text.startswith("6 pieces"), (f.name, text, err)


@pytest.mark.slow
def test_a_scan_wider_than_opencvs_remap_limit(capsys, solved, tmp_path):
    import cv2

    img = cv2.imread(str(solved / "scans" / "scan_001.png"))
    wide = np.concatenate([img, np.broadcast_to(img[:, :1], (img.shape[0], 33000 - img.shape[1], 3))], axis=1)
    cv2.imwrite(str(tmp_path / "wide.png"), wide)
    code, text, err = _run(capsys, "inspect", tmp_path / "wide.png", "--out", tmp_path / "i", "--quiet")
    assert code == 0 and text.startswith("6 pieces"), err


def test_a_boundary_longer_than_opencvs_remap_limit():
    from jigsolve.vision.colour import boundary_colours

    img = np.full((300, 300, 3), 200, np.uint8)
    t = np.linspace(0, 2 * np.pi, 40000, endpoint=False)
    b = np.stack([150 + 100 * np.cos(t), 150 + 100 * np.sin(t)], axis=1)
    lab = boundary_colours(img, b)
    assert lab.shape == (40000, 3) and np.allclose(lab, lab[0])


def test_names_that_are_not_utf8_or_very_long(capsys, solved):
    root = Path(os.fsdecode(bytes(solved) + b"/odd_\xff_dir"))
    root.mkdir(exist_ok=True)
    long_name = root / ("s" * 240 + ".png")
    long_name.write_bytes((solved / "scans" / "scan_001.png").read_bytes())
    out = Path(os.fsdecode(bytes(solved) + b"/out_\xfe"))
    code, text, err = _run(capsys, "solve", root, "--out", out, "--quiet")
    assert code == 0, err
    assert (out / "solution.json").is_file() and any(p.name.startswith("overlay_001_sss") for p in out.iterdir())


@pytest.mark.slow
def test_mujoco_gl_unusable_falls_back(solved, tmp_path):
    env = dict(os.environ, MUJOCO_GL="bogus")
    res = subprocess.run([sys.executable, "-m", "jigsolve.cli", "robot", "assemble",
                          str(solved / "out" / "solution.json"), "--out", str(tmp_path / "r.png"), "--pieces", "2",
                          "--quiet"], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode in (0, 1) and "Traceback" not in res.stderr and (tmp_path / "r.png").is_file()


def _overlapping_scan(path: Path, src: Path) -> float:
    """Write ``src`` with one piece moved onto its nearest neighbour; the merged blob's share of area."""
    from scipy.ndimage import center_of_mass

    from jigsolve.vision import read_image
    from jigsolve.vision.segment import SegmentConfig, segment

    rgb = read_image(str(src))
    lab = segment(rgb, SegmentConfig()).labels
    n = int(lab.max())
    cents = np.array(center_of_mass(np.ones_like(lab), lab, range(1, n + 1)))
    d = np.linalg.norm(cents[:, None] - cents[None], axis=-1) + np.eye(n) * 1e9
    a, b = np.unravel_index(np.argmin(d), d.shape)
    bg = np.median(rgb[lab == 0], axis=0).astype(np.uint8)
    for t in np.linspace(0.3, 0.8, 26):
        shift = np.round((cents[b] - cents[a]) * t).astype(int)
        ys, xs = np.nonzero(lab == a + 1)
        out = rgb.copy()
        out[ys, xs] = bg
        ty, tx = ys + shift[0], xs + shift[1]
        if ty.min() < 0 or tx.min() < 0 or ty.max() >= lab.shape[0] or tx.max() >= lab.shape[1]:
            continue
        out[ty, tx] = rgb[ys, xs]
        new = segment(out, SegmentConfig()).labels
        sizes = np.bincount(new.ravel())[1:]
        share = sizes.max() / np.median(sizes)
        if len(sizes) == n - 1 and 1.8 < share < 2.1:
            from PIL import Image
            Image.fromarray(out).save(path)
            return float(share)
    raise AssertionError("no overlap found")


def test_two_overlapping_pieces_are_not_taken_for_one(capsys, tmp_path):
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    make_synth(SynthConfig(cut=CutConfig(rows=3, cols=4), scan=ScanConfig(px=100, per_sheet=12), seed=3)).write(
        tmp_path / "s")
    _overlapping_scan(tmp_path / "ov.png", tmp_path / "s" / "scan_001.png")
    code, text, err = _run(capsys, "inspect", tmp_path / "ov.png", "--out", tmp_path / "i", "--quiet")
    assert code == 0 and text.startswith("10 pieces") and "too large for one piece" in text


def test_a_simulation_mujoco_had_to_reset_gives_no_verdict():
    from jigsolve.robot.controllers import SimulationUnstable
    from jigsolve.robot.experiments import SweepConfig, mate, mating_pair, rotation_sweep

    cfg = SweepConfig()
    fixed, moving = mating_pair(cfg)
    with pytest.raises(SimulationUnstable):
        mate(fixed, moving, (0.0, 0.0, float("nan")), cfg, seed=1)
    with pytest.raises(ValueError, match="finite"):
        rotation_sweep([float("nan")], 1, cfg)


@pytest.mark.slow
def test_a_dask_address_where_nothing_listens_is_one_line(capsys, solved, tmp_path):
    import time

    t0 = time.perf_counter()
    code, _, err = _run(capsys, "match", solved / "out" / "solution.json", "--out", tmp_path / "m", "--quiet",
                        "--dask", "tcp://127.0.0.1:9")
    assert code == 2 and "no dask scheduler answered at 'tcp://127.0.0.1:9'" in _one_line(err)
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "m").exists()


def test_images_decoded_in_threads_leave_the_standard_error_where_it_was(monkeypatch):
    """Decoding hides what OpenCV and libpng print by pointing descriptor 2 at /dev/null for the while; the
    outputs decode the scans in threads.  Each thread saving and restoring it alone left it on /dev/null
    whenever two overlapped, and the solve's warnings after it were lost (about one run in three)."""
    import threading
    import time

    from jigsolve.vision import image

    monkeypatch.setattr(sys, "stderr", sys.__stderr__)     # the process's descriptor 2, as the command has it
    before = os.fstat(2)

    def decode_many():
        for _ in range(50):
            with image._quiet_stderr():
                time.sleep(0.0005)                          # overlap with the other threads

    threads = [threading.Thread(target=decode_many) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    after = os.fstat(2)
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)
