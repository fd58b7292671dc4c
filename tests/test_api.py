"""The Python API: the README's example runs as written, and unusable input is one InputError."""

import re
from pathlib import Path

import pytest

import jigsolve
from jigsolve.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def _readme_example() -> str:
    section = README.read_text().split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["generate", "--out", "scans", "--rows", "3", "--cols", "4", "--px", "80", "--quiet"]) == 0
    capsys.readouterr()
    exec(compile(_readme_example(), "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("3 4 complete") and out.count("piece ") == 3
    assert {"solution.json", "solution.png", "report.html"} <= {p.name for p in (tmp_path / "solved").iterdir()}
    sol = jigsolve.solve("scans", workers=1)
    assert sol.complete and len(sol.pieces) == 12 and sol.frame_cycle is not None


def test_unusable_input_is_one_input_error(tmp_path):
    (tmp_path / "bad.png").write_bytes(b"junk")
    with pytest.raises(jigsolve.InputError, match="bad.png: not a readable image"):
        jigsolve.solve(tmp_path)
    with pytest.raises(jigsolve.InputError, match="both rows and cols"):
        jigsolve.solve(tmp_path, rows=3)
    with pytest.raises(jigsolve.InputError, match="no such file"):
        jigsolve.inspect(tmp_path / "nowhere")


@pytest.mark.parametrize("kwargs, says", [({"puzzles": 0}, "whole number of at least 1"),
                                          ({"rows": 4}, "both rows and cols"),
                                          ({"grids": [(3, 4), (4, 5)], "puzzles": 3}, "2 grids given")])
def test_grid_arguments_that_cannot_go_together_are_refused_before_any_image_is_read(tmp_path, kwargs, says):
    with pytest.raises(jigsolve.InputError, match=says):
        jigsolve.solve([str(tmp_path / "no such scan.png")], **kwargs)   # not "no input images"
