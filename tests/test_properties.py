"""Property-based tests (hypothesis) of the JSON reader and the argument parser: any input gives an answer or
one clear error, never another exception; whatever the parser accepts is finite and in range."""

import copy
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jigsolve.cli import UsageError, build_parser
from jigsolve.model import Piece, Placement, PuzzleSolution, Side, Solution, read_solution, write_solution

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2 ** 80), 2 ** 80) | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda kids: st.lists(kids, max_size=5) | st.dictionaries(st.text(max_size=6), kids, max_size=5),
    max_leaves=20)


def _valid_document(tmp_path) -> dict:
    pieces = [Piece(id=k, source="scan.png", centroid=(10.0 * k, 5.0), corners=[[0, 0], [0, 9], [9, 9], [9, 0]],
                    sides=[Side("flat"), Side("tab", points=[[0, 0], [1, 1], [2, 0]], arclength=3.0),
                           Side("blank"), Side("flat")],
                    outline=[[0, 0], [0, 9], [9, 9], [9, 0]]) for k in range(3)]
    pz = PuzzleSolution(1, 3, [Placement(k, 0, k, [[1, 0, k], [0, 1, 0]]) for k in range(3)])
    path = tmp_path / "valid.json"
    write_solution(Solution((pz,), tuple(pieces), stats={"piece_px": 9.0}), path)
    return json.loads(path.read_text())


def _paths(doc, prefix=()):
    """Every place in the document that a value can be put."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _put(doc, path, value):
    if not path:
        return value
    d = copy.deepcopy(doc)
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return d


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    return _valid_document(tmp_path_factory.mktemp("doc"))


@SETTINGS
@given(data=st.data(), value=json_values)
def test_any_value_anywhere_reads_or_fails_with_one_line_naming_the_file(tmp_path, valid, data, value):
    path = data.draw(st.sampled_from(list(_paths(valid))))
    doc = _put(valid, path, value)
    f = tmp_path / "doc.json"
    f.write_text(json.dumps(doc))
    try:
        sol = read_solution(f)
    except ValueError as e:
        msg = str(e)
        assert msg.startswith(str(f)) and "\n" not in msg
    else:
        for p in sol.pieces:
            assert all(math.isfinite(v) for v in p.centroid)
        ids = [p.id for p in sol.pieces]
        assert len(set(ids)) == len(ids)
        for pz in sol.puzzles:
            for pl in pz.placements:
                assert pl.piece in ids and 0 <= pl.row < pz.rows and 0 <= pl.col < pz.cols


@SETTINGS
@given(text=st.binary(max_size=300))
def test_any_bytes_read_or_fail_with_one_line(tmp_path, text):
    f = tmp_path / "doc.json"
    f.write_bytes(text)
    with pytest.raises(ValueError, match="doc.json"):
        read_solution(f)


NUMERIC = {  # command, option, (low, high) of what may pass
    ("generate",): {"--rows": (1, 1000), "--cols": (1, 1000), "--seed": (0, 2 ** 32 - 1), "--px": (40, 2000),
                    "--noise": (0, 10), "--cell-mm": (0, 1000), "--per-sheet": (1, 1000), "--puzzles": (1, 50)},
    ("inspect", "x"): {"--samples": (8, 1024), "--scale-tolerance": (0, 1), "--max-pixels": (0.01, 2000)},
    ("match", "x"): {"--top-k": (1, 1000), "--slack": (0, 16)},
    ("solve", "x"): {"--rows": (2, 1000), "--cols": (2, 1000), "--kbest": (1, 100_000)},
    ("robot", "assemble", "s.json"): {"--cell-mm": (5, 200), "--pieces": (1, 1_000_000)},
    ("robot", "sweep"): {"--trials": (1, 10_000), "--seed": (0, 2 ** 32 - 1)},
}
CASES = [(cmd, opt, rng) for cmd, opts in NUMERIC.items() for opt, rng in opts.items()]


@SETTINGS
@given(case=st.sampled_from(CASES),
       value=st.one_of(st.integers(-(2 ** 40), 2 ** 40).map(str), st.floats().map(repr), st.text(max_size=12),
                       st.sampled_from(["nan", "inf", "-inf", "1e309", "-0", "0", "1"])))
def test_the_parser_accepts_only_finite_values_in_range(case, value):
    cmd, opt, (lo, hi) = case
    try:
        args = build_parser().parse_args([*cmd, f"{opt}={value}"])
    except UsageError as e:
        assert opt in str(e) and "\n" not in str(e)
    else:
        v = getattr(args, opt.lstrip("-").replace("-", "_"))
        assert math.isfinite(v) and lo <= v <= hi
