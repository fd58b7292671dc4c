"""report.html: the summary page of a solve: what was found and placed, the inputs as thumbnails, the frame cycle,
the statistics, the timings and the warnings, with links to the guide and to the full-size images beside it."""

from __future__ import annotations

import html
import json
from urllib.parse import quote

STYLE = ("<style>body{font-family:system-ui,sans-serif;margin:1em 2em;max-width:75em;color:#222} "
         "td,th{padding:2px 8px;text-align:left;vertical-align:top} img.solution{max-width:100%;max-height:70vh;"
         "border:1px solid #ccc} .cards{display:flex;flex-wrap:wrap;gap:1em} .card{width:15em;font-size:.9em} "
         ".card img{width:100%;border:1px solid #ccc} a.guide{display:inline-block;padding:.5em 1em;"
         "background:#ffe680;border:1px solid #d4a000;border-radius:4px;color:#000;text-decoration:none} "
         "ul.messages li{margin:.2em 0} pre{white-space:pre-wrap;font-size:.85em}</style>")


def _esc(v) -> str:
    return html.escape(str(v))


def _table(rows, head=None) -> str:
    top = "<tr>" + "".join(f"<th>{_esc(h)}</th>" for h in head) + "</tr>" if head else ""
    return "<table>" + top + "".join("<tr>" + "".join(f"<td>{_esc(c)}</td>" for c in row) + "</tr>"
                                     for row in rows) + "</table>"


def _rounds(rounds: list[dict]) -> str:
    """The verification loop's rounds (Fig. 1): one row each, the matings it checked and their verdicts."""
    if not rounds:
        return ""
    keys = ("round", "matings", "verified", "correct", "incorrect", "undecidable", "cost", "changed")
    head = ("round", "matings", "verified", "correct", "incorrect", "undecidable", "cost", "cells changed")
    checked = "".join(
        f"<details><summary>round {r['round']}: {len(r.get('checked', []))} matings checked</summary><p>"
        + ", ".join(f"{c['a'][0]}.{c['a'][1]}&ndash;{c['b'][0]}.{c['b'][1]} {_esc(c['verdict'])}"
                    for c in r.get("checked", [])) + "</p></details>" for r in rounds)
    return ("<h2>Verification rounds</h2><p>Each round verifies the matings of the global solution not verified "
            "before; a correct one gets score 0 (and almost infinity for every other mating of its two sides), an "
            "incorrect one almost infinity; then it is solved again. Matings are piece.side pairs.</p>"
            + _table([[r.get(k) for k in keys] for r in rounds], head) + checked)


def _cycle(result, info: dict) -> str:
    free = info.get("frame_free")
    if result.frame_cycle:
        return " &rarr; ".join(str(p) for p in result.frame_cycle)
    if free:
        return (f"none: assembled without a frame, as {len(free['clusters'])} clusters of "
                f"{', '.join(map(str, free['clusters'])) or 0} pieces (numbered on the solution)")
    return "none: pieces missing from the frame, so frame and interior were filled together"


def _puzzles(sol, info: dict) -> str:
    """One row per puzzle: its grid, pieces placed, and how sure the solver is of its matings."""
    conf = info.get("confidence") or []
    rows = []
    for k, pz in enumerate(sol.puzzles):
        c = conf[k] if k < len(conf) else {}
        closed = c.get("loops_closed") or ["", ""]
        rows.append([k + 1, f"{pz.rows} x {pz.cols}", len(pz.placements), c.get("sure", ""), c.get("dear", ""),
                     c.get("blocked", ""), c.get("impossible", ""), f"{closed[0]} of {closed[1]}"])
    head = ("puzzle", "grid", "placed", "sure matings (share)", "dear", "dear and blocked", "impossible",
            "2 x 2 loops closed")
    return _table(rows, head) if rows else ""


def _inputs(result, outputs: list[str], overlays: list[str], thumbs: dict) -> str:
    """Each input as a card: its thumbnail, the pieces found on it, links to its overlay and assembly map."""
    sol = result.solution
    cards = []
    for i, src in enumerate(result.sources):
        found = sum(1 for p in sol.pieces if p.source == src)
        rejected = sum(1 for r in sol.rejected if r.get("source") == src)
        amap = next((n for n in outputs if n.startswith(f"assembly_map_{i + 1:03d}_")), None)
        links = [f"<a href='{quote(overlays[i])}'>overlay</a>"] if i < len(overlays) else []
        links += [f"<a href='{quote(amap)}'>assembly map</a>"] if amap else []
        img = f"<img src='{thumbs[src]}' alt='{_esc(src)}'>" if src in thumbs else ""
        cards.append(f"<div class='card'>{img}<div>{_esc(src)}</div><div>{found} pieces, {rejected} blobs "
                     f"rejected</div><div>{' &middot; '.join(links)}</div></div>")
    return "<div class='cards'>" + "".join(cards) + "</div>"


def _statistics(info: dict) -> str:
    """The assembly's statistics: numbers and words in a table, the structured ones folded away as JSON."""
    shown = [(k, v) for k, v in info.items() if k not in ("timings", "confidence")]
    plain = [(k, v) for k, v in shown if not isinstance(v, (dict, list))]
    nested = [(k, v) for k, v in shown if isinstance(v, (dict, list))]
    return _table(plain) + "".join(f"<details><summary>{_esc(k)}</summary><pre>{_esc(json.dumps(v, indent=1))}"
                                   "</pre></details>" for k, v in nested)


def report_html(result, outputs: list[str], overlays: list[str], thumbs: dict | None = None) -> str:
    """The report page of a :class:`jigsolve.api.Result`, linking the files named in ``outputs`` and ``overlays``.

    Parameters
    ----------
    result : jigsolve.api.Result
    outputs : list of str
        Files written beside it (solution.png, solution_puzzle_K.png, assembly maps, guide.html).
    overlays : list of str
        The overlay images, one per scan, in the order of ``result.sources``.
    thumbs : dict of str to str, optional
        Source -> a thumbnail's data URL (:func:`jigsolve.files.jpeg_data_url`), shown on the page itself.

    Returns
    -------
    str
        The HTML page.
    """
    sol = result.solution
    info = sol.stats.get("assembly", {})
    messages = list(result.errors) + list(result.warnings) + list(result.messages)
    placed = sum(len(pz.placements) for pz in sol.puzzles)
    singles = [n for n in outputs if n.startswith("solution_puzzle_")]
    page = ["<!doctype html><meta charset='utf-8'><meta name='viewport' content='width=device-width, "
            "initial-scale=1'><title>jigsolve report</title>", STYLE, "<h1>jigsolve report</h1>",
            f"<p>{len(sol.pieces)} pieces found in {len(result.sources)} images ({len(sol.rejected)} blobs "
            f"rejected); {placed} placed in {len(sol.puzzles)} puzzle{'s' if len(sol.puzzles) != 1 else ''}, "
            f"{len(sol.unplaced)} unplaced: {'complete' if result.complete else 'partial'} solution.</p>",
            "<p><a class='guide' href='guide.html'>Open the assembly guide</a> &nbsp;tap a piece on a scan to see "
            "its cell and the turn to make, or walk through the assembly piece by piece.</p>"
            if "guide.html" in outputs else "",
            f"<h2>Messages ({len(messages)})</h2><ul class='messages'>"
            + "".join(f"<li>{_esc(m)}</li>" for m in messages) + "</ul>" if messages else "",
            "<h2>Solution</h2><a href='solution.png'><img class='solution' src='solution.png'></a>"
            if "solution.png" in outputs else "",
            "<p>Each puzzle alone: " + ", ".join(f"<a href='{quote(n)}'>{_esc(n)}</a>" for n in singles) + "</p>"
            if singles else "", _puzzles(sol, info),
            "<h2>Inputs</h2>" + _inputs(result, outputs, overlays, thumbs or {}),
            f"<h2>Frame cycle</h2><p>{_cycle(result, info)}</p>",
            _rounds(sol.stats.get("verification", [])),
            "<h2>Statistics</h2>" + _statistics(info),
            "<h2>Timings (s)</h2>" + _table(result.timings.items())]
    return "\n".join(page) + "\n"
