"""guide.html: the turn a person makes, the walk's order, the page's data, and the page in a real browser."""

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from jigsolve.model import Placement, PuzzleSolution
from jigsolve.outputs.guide import GuideConfig, assembly_order, guide_data, guide_html, turn_text

SHOTS = Path(__file__).resolve().parents[2] / "test-output"   # screenshots of the browser test (git-ignored)


def _rot(deg: float, mirror: bool = False) -> np.ndarray:
    a = np.radians(deg)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return np.hstack([R @ np.diag([1, -1]) if mirror else R, [[0], [0]]])


@pytest.mark.parametrize("deg, text, signed", [(0, "no turn", 0), (90, "turn 90° clockwise", 90),
                                               (270, "turn 90° anticlockwise", -90),
                                               (181, "turn 179° anticlockwise", -179), (358.5, "no turn", -1.5)])
def test_the_turn_is_the_shorter_way_round(deg, text, signed):
    assert turn_text(deg) == (text, signed)


def test_a_back_is_turned_over_first_and_its_rotation_read_after_the_flip():
    pl = Placement(0, 0, 0, _rot(90, mirror=True))
    assert pl.mirrored and round(pl.rotation_deg) == 90
    assert turn_text(pl.rotation_deg, pl.mirrored)[0] == "turn it over top to bottom, then turn 90° clockwise"


def test_the_walk_lays_the_frame_clockwise_from_the_top_left_then_the_interior_row_by_row():
    cells = [(r, c) for r in range(3) for c in range(4)]
    pz = PuzzleSolution(3, 4, [Placement(10 * r + c, r, c, _rot(0)) for r, c in cells])
    assert assembly_order(pz) == [0, 1, 2, 3, 13, 23, 22, 21, 20, 10, 11, 12]
    strip = PuzzleSolution(1, 3, [Placement(c, 0, c, _rot(0)) for c in range(3)])
    assert assembly_order(strip) == [0, 1, 2]
    holed = PuzzleSolution(3, 3, [Placement(10 * r + c, r, c, _rot(0)) for r, c in cells if c < 3 and (r, c) != (0, 1)])
    assert assembly_order(holed) == [0, 2, 12, 22, 21, 20, 10, 11]


def test_the_config_checks_its_values():
    for bad in ({"scan_px": 10}, {"jpeg_quality": 0}, {"doubt": 0}):
        with pytest.raises(ValueError):
            GuideConfig(**bad)


def _data(page: str) -> dict:
    return json.loads(re.search(r'<script type="application/json" id="data">(.*?)</script>', page, re.S)
                      .group(1).replace("<\\/", "</"))


@pytest.mark.slow
def test_the_guide_holds_every_piece_its_cell_and_turn_and_needs_no_other_file(solved):
    result, out = solved
    page = (out / "guide.html").read_text()
    assert not re.search(r"""(src|href)=["'](?!data:|#)""", page)   # nothing loaded from beside it or the network
    data = _data(page)
    assert len(data["scans"]) == 2 and len(data["solutions"]) == 1 and data["complete"]
    pz = result.solution.puzzles[0]
    for pl in pz.placements:
        rec = data["pieces"][str(pl.piece)]
        assert (rec["row"], rec["col"], rec["status"]) == (pl.row, pl.col, "placed")
        assert rec["turn"] == turn_text(pl.rotation_deg, pl.mirrored)[0]
    assert sorted(data["order"]) == sorted(pl.piece for pl in pz.placements)
    # the outlines on the solution lie inside its picture, each piece's centre inside its cell's area
    sol = data["solutions"][0]
    for p in sol["pieces"]:
        xy = np.array([list(map(float, q.split(","))) for q in p["points"].split()])
        assert xy.min() >= 0 and (xy.max(axis=0) <= (sol["width"], sol["height"])).all()
        rec = data["pieces"][str(p["id"])]
        cell_w, cell_h = sol["width"] / pz.cols, sol["height"] / pz.rows
        assert int(p["centre"][0] // cell_w) == rec["col"] and int(p["centre"][1] // cell_h) == rec["row"]


@pytest.mark.slow
def test_an_unplaced_piece_and_an_impossible_mating_are_shown_with_their_reasons(solved):
    from dataclasses import replace

    result, _ = solved
    sol = result.solution
    pz = sol.puzzles[0]
    gone, (a, b) = pz.placements[-1].piece, (pz.placements[0].piece, pz.placements[1].piece)
    stats = json.loads(json.dumps(sol.stats))
    stats["assembly"]["confidence"][0]["matings"].append({"a": [a, 2], "b": [b, 0], "cost": None, "margin": 0.0,
                                                         "loops": [0, 1]})
    less = replace(sol, puzzles=(replace(pz, placements=pz.placements[:-1]),),
                   unplaced=({"piece": gone, "reason": "interior piece left over: no free cell"},), stats=stats)
    data = guide_data(replace(result, solution=less, complete=False), {s: _image(s) for s in result.sources})
    assert data["pieces"][str(gone)]["status"] == "unplaced"
    assert data["pieces"][str(gone)]["reason"] == "interior piece left over: no free cell"
    assert data["matings"] == [{"a": a, "b": b, "sides": [2, 0], "puzzle": 0, "kind": "impossible",
                                "reason": "the two sides cannot mate (their shapes do not fit)"}]
    assert "partial solution" in guide_html(data)


def _image(src):
    from jigsolve.vision import read_image

    return read_image(src)


def _browser():
    """A headless Chromium driven by selenium, or a skip naming what is missing."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("the browser test needs selenium (pip install selenium; make test installs it)")
    chromium, driver = shutil.which("chromium") or shutil.which("chromium-browser"), shutil.which("chromedriver")
    if not (chromium and driver):
        pytest.skip("the browser test needs Debian's chromium and chromium-driver (apt-get install chromium "
                    "chromium-driver; .ci/run installs them)")
    opts = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,900"):
        opts.add_argument(arg)
    opts.binary_location = chromium
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=opts)


@pytest.mark.slow
def test_in_a_real_browser_a_tapped_piece_lights_its_cell_and_a_tapped_cell_its_piece(solved):
    result, out = solved
    by_cell = {(pl.row, pl.col): pl for pl in result.solution.puzzles[0].placements}
    browser = _browser()
    try:
        browser.get((out / "guide.html").resolve().as_uri())
        errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
        assert not errors, errors
        # a piece on the second scan: its cell in the solution lights up, with the turn to make
        browser.find_element("id", "tab-1").click()
        piece = browser.find_elements("css selector", "#scan-1 polygon")[2]
        pid = int(piece.get_attribute("data-id"))
        piece.click()
        lit = browser.find_elements("css selector", "#sol-0 polygon.lit")
        assert [int(e.get_attribute("data-id")) for e in lit] == [pid]
        pl = next(p for p in by_cell.values() if p.piece == pid)
        info = browser.find_element("id", "info").text
        assert f"row {pl.row}, column {pl.col}" in info and turn_text(pl.rotation_deg)[0] in info
        # hovering previews a piece in both views
        from selenium.webdriver.common.action_chains import ActionChains

        other = browser.find_elements("css selector", "#scan-1 polygon")[0]
        ActionChains(browser).move_to_element(other).perform()
        hovered = {e.get_attribute("data-id") for e in browser.find_elements("css selector", "polygon.hover")}
        assert hovered == {other.get_attribute("data-id")}
        assert len(browser.find_elements("css selector", "polygon.hover")) == 2
        # a piece in the solution: it lights up on its scan, which is shown
        target = by_cell[(2, 3)]
        browser.find_element("css selector", f'#sol-0 polygon[data-id="{target.piece}"]').click()
        on_scan = [e for e in browser.find_elements("css selector", "figure[id^=scan-] polygon.lit")]
        assert [int(e.get_attribute("data-id")) for e in on_scan] == [target.piece] and on_scan[0].is_displayed()
        # the walk starts at the top-left corner; find by row and column
        browser.find_element("id", "next").click()
        assert browser.find_element("id", "step").text == "step 1 of 12 (frame)"
        assert f"piece {by_cell[(0, 0)].piece} " in browser.find_element("id", "info").text
        row, col = browser.find_element("id", "find-row"), browser.find_element("id", "find-col")
        row.clear(), row.send_keys("1"), col.clear(), col.send_keys("2")
        browser.find_element("css selector", "#find button").click()
        assert f"piece {by_cell[(1, 2)].piece} " in browser.find_element("id", "info").text
        SHOTS.mkdir(exist_ok=True)
        browser.save_screenshot(str(SHOTS / "guide.png"))
        browser.set_window_size(390, 844)   # a phone's screen: everything still reachable
        assert browser.find_element("id", "next").is_displayed()
        assert browser.execute_script("return document.documentElement.scrollWidth") <= 400
        browser.save_screenshot(str(SHOTS / "guide_phone.png"))
    finally:
        browser.quit()
