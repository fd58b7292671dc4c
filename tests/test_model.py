import json

import numpy as np
import pytest

from jigsolve.model import (FORMAT, Piece, Placement, PuzzleSolution, Side, Solution, piece_kind_from_sides,
                            read_solution, solution_from_dict, solution_to_dict, write_solution)


def _piece(i, kinds=("flat", "tab", "blank", "flat")):
    return Piece(id=i, source="a.png", centroid=(10.0 + i, 20.0), corners=[[0, 0], [0, 9], [9, 9], [9, 0]],
                 sides=tuple(Side(k) for k in kinds), outline=[[0, 0], [0, 9], [9, 9], [9, 0]])


def test_piece_kind_from_flat_sides():
    assert piece_kind_from_sides(["flat", "flat", "tab", "blank"]) == "corner"
    assert piece_kind_from_sides(["flat", "tab", "tab", "blank"]) == "edge"
    assert piece_kind_from_sides(["tab", "tab", "blank", "blank"]) == "interior"
    assert _piece(0).kind == "corner"


def test_values_are_immutable():
    p = _piece(0)
    with pytest.raises(ValueError):
        p.corners[0, 0] = 5.0
    with pytest.raises(AttributeError):
        p.id = 3  # type: ignore[misc]


def test_bad_values_name_the_problem():
    with pytest.raises(ValueError, match="side kind"):
        Side("bump")
    with pytest.raises(ValueError, match="4 corners"):
        Piece(id=1, source="a", centroid=(0, 0), corners=[[0, 0]] * 3, sides=("tab",) * 4)
    with pytest.raises(ValueError, match="outside"):
        PuzzleSolution(2, 2, (Placement(1, 2, 0, np.eye(2, 3)),))


def test_rotation_and_mirror_from_transform():
    a = np.radians(30)
    t = [[np.cos(a), -np.sin(a), 5], [np.sin(a), np.cos(a), 7]]
    pl = Placement(piece=1, row=0, col=0, transform=t)
    assert pl.rotation_deg == pytest.approx(30.0)
    assert not pl.mirrored
    m = Placement(piece=1, row=0, col=0, transform=[[-1, 0, 0], [0, 1, 0]])
    assert m.mirrored


def test_json_round_trip(tmp_path):
    a = np.radians(200)
    sol = Solution(
        puzzles=(PuzzleSolution(1, 2, (Placement(0, 0, 0, [[np.cos(a), -np.sin(a), 1], [np.sin(a), np.cos(a), 2]]),
                                       Placement(1, 0, 1, np.eye(2, 3)))),),
        pieces=(_piece(0), _piece(1, ("flat", "flat", "blank", "flat"))),
        unplaced=({"piece": 5, "reason": "no mate"},),
        rejected=({"source": "a.png", "centroid": [1, 2], "reason": "too small"},),
        stats={"seconds": 1.5},
    )
    path = tmp_path / "s.json"
    write_solution(sol, path)
    d = json.loads(path.read_text())
    assert d["format"] == FORMAT
    assert d["puzzles"][0]["placements"][0]["rotation_deg"] == pytest.approx(200.0)
    assert d["pieces"][0]["kind"] == "corner"
    back = read_solution(path)
    assert solution_to_dict(back) == d
    assert back.puzzles[0].placements[0].rotation_deg == pytest.approx(200.0)
    assert back.unplaced[0]["reason"] == "no mate"


def test_read_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    with pytest.raises(ValueError, match="bad.json"):
        read_solution(bad)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"format": "other/2"}))
    with pytest.raises(ValueError, match="wrong.json.*not a jigsolve-solution/1"):
        read_solution(wrong)
    with pytest.raises(ValueError, match="no such file"):
        read_solution(tmp_path / "missing.json")


def test_kind_must_agree_with_sides():
    d = solution_to_dict(Solution((), (_piece(0),)))
    d["pieces"][0]["kind"] = "interior"
    with pytest.raises(ValueError, match="disagrees"):
        solution_from_dict(d)


def test_side_colours_round_trip_and_must_match_the_samples(tmp_path):
    pts = [[0, 0], [1, 0], [2, 0.5]]
    cols = [[50.0, 10.0, -5.0], [51.0, 11.0, -4.0], [52.25, 12.0, -3.0]]
    p = Piece(id=0, source="a.png", centroid=(0, 0), corners=[[0, 0], [0, 9], [9, 9], [9, 0]],
              sides=(Side("tab", points=pts, arclength=2.1, colours=cols),) + (Side("flat"),) * 3)
    path = tmp_path / "c.json"
    write_solution(Solution((), (p,)), path)
    back = read_solution(path).pieces[0].sides[0]
    np.testing.assert_allclose(back.colours, np.round(cols, 1))
    with pytest.raises(ValueError, match="side colours"):
        Side("tab", points=pts, colours=cols[:2])


def test_side_strips_round_trip_and_must_match_the_samples(tmp_path):
    import json

    pts = [[0, 0], [1, 0], [2, 0.5]]
    strip = np.arange(27, dtype=float).reshape(3, 3, 3) + 0.04
    p = Piece(id=0, source="a.png", centroid=(0, 0), corners=[[0, 0], [0, 9], [9, 9], [9, 0]],
              sides=(Side("tab", points=pts, arclength=2.1, strip=strip),) + (Side("flat"),) * 3)
    path = tmp_path / "s.json"
    write_solution(Solution((), (p,)), path)
    np.testing.assert_allclose(read_solution(path).pieces[0].sides[0].strip, np.round(strip, 1))
    with pytest.raises(ValueError, match="side strip"):
        Side("tab", points=pts, strip=strip[:2])
    with pytest.raises(ValueError, match="side strip"):
        Side("tab", points=pts, strip=strip[:, :, :2])
    d = json.loads(path.read_text())
    d["pieces"][0]["side_strips"][0] = d["pieces"][0]["side_strips"][0][:2]
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="side_strips"):
        read_solution(path)


def test_piece_scale_round_trips_and_must_be_positive(tmp_path):
    from dataclasses import replace

    p = replace(_piece(0), scale=1.25)
    path = tmp_path / "s.json"
    write_solution(Solution((), (p, _piece(1))), path)
    back = read_solution(path).pieces
    assert back[0].scale == 1.25 and back[1].scale == 1.0
    assert "scale" not in json.loads(path.read_text())["pieces"][1]   # the usual case stays out of the file
    with pytest.raises(ValueError, match="piece 0: scale must be a positive number"):
        replace(_piece(0), scale=0.0)


def _full_piece(i, source="scan.png"):
    rng = np.random.default_rng(i)
    sides = tuple(Side(k, points=rng.normal(size=(16, 2)) * 40, arclength=float(rng.uniform(50, 90)),
                       colours=rng.normal(size=(16, 3)) * 30, strip=rng.normal(size=(16, 3, 3)) * 30)
                  for k in ("tab", "blank", "tab", "blank"))
    return Piece(id=i, source=source, centroid=tuple(rng.uniform(0, 900, 2)), corners=rng.uniform(0, 900, (4, 2)),
                 sides=sides, outline=rng.uniform(0, 900, (300, 2)), scale=1.0 + i / 7)


def test_the_file_is_the_standard_librarys_json_of_the_solution(tmp_path):
    sol = Solution((PuzzleSolution(1, 2, (Placement(0, 0, 0, np.eye(2, 3)), Placement(1, 0, 1, np.eye(2, 3)))),),
                   (_full_piece(0), _full_piece(1)), stats={"seconds": 1.25, "rounds": 3})
    write_solution(sol, tmp_path / "s.json")
    expected = json.dumps(solution_to_dict(sol), separators=(",", ":")) + "\n"
    assert (tmp_path / "s.json").read_text() == expected


def test_a_file_name_that_is_not_utf8_is_written_as_the_standard_library_writes_it(tmp_path):
    sol = Solution((), (_full_piece(0, source=b"scan-\xff.png".decode("utf-8", "surrogateescape")),))
    write_solution(sol, tmp_path / "s.json")
    assert (tmp_path / "s.json").read_text() == json.dumps(solution_to_dict(sol), separators=(",", ":")) + "\n"


def test_a_file_the_standard_library_reads_is_read(tmp_path):
    d = solution_to_dict(Solution((), (_piece(0),), stats={"margin": float("nan"), "big": 10 ** 30}))
    (tmp_path / "s.json").write_text(json.dumps(d))
    back = read_solution(tmp_path / "s.json")
    assert np.isnan(back.stats["margin"]) and back.stats["big"] == 10 ** 30


def test_a_stat_no_json_can_hold_is_refused_as_before(tmp_path):
    with pytest.raises(TypeError, match="not JSON serializable"):
        write_solution(Solution((), (_piece(0),), stats={"when": object()}), tmp_path / "s.json")
    assert not (tmp_path / "s.json").exists()
