"""report.html: one self-contained page of a solve's inputs, pictures, frame cycle, statistics and timings."""

from __future__ import annotations

import html
from urllib.parse import quote

STYLE = ("<style>body{font-family:sans-serif;margin:2em} img{max-width:100%;border:1px solid #ccc} "
         "td{padding:2px 8px}</style>")


def _table(rows) -> str:
    return "<table>" + "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>"
                               for k, v in rows) + "</table>"


def _images(names) -> str:
    return "".join(f"<img src='{quote(n)}'>" for n in names)


def _rounds(rounds: list[dict]) -> str:
    """The verification loop's rounds (Fig. 1): one row each, the matings it checked and their verdicts."""
    if not rounds:
        return ""
    head = ("round", "matings", "verified", "correct", "incorrect", "undecidable", "cost", "cells changed")
    rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(r.get(k)))}</td>" for k in
                                    ("round", "matings", "verified", "correct", "incorrect", "undecidable", "cost",
                                     "changed")) + "</tr>" for r in rounds)
    checked = "".join(
        f"<details><summary>round {r['round']}: {len(r.get('checked', []))} matings checked</summary><p>"
        + ", ".join(f"{c['a'][0]}.{c['a'][1]}&ndash;{c['b'][0]}.{c['b'][1]} {html.escape(c['verdict'])}"
                    for c in r.get("checked", [])) + "</p></details>" for r in rounds)
    return ("<h2>Verification rounds</h2><p>Each round verifies the matings of the global solution not verified "
            "before; a correct one gets score 0 (and almost infinity for every other mating of its two sides), an "
            "incorrect one almost infinity; then it is solved again. Matings are piece.side pairs.</p><table><tr>"
            + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + rows + "</table>" + checked)


def report_html(result, outputs: list[str], overlays: list[str]) -> str:
    """The report page of a :class:`jigsolve.api.Result`, linking the images named in ``outputs`` and ``overlays``.

    Parameters
    ----------
    result : jigsolve.api.Result
    outputs : list of str
        Files written beside it (solution.png, assembly maps).
    overlays : list of str
        The overlay images, one per scan.

    Returns
    -------
    str
        The HTML page.
    """
    sol = result.solution
    info = sol.stats.get("assembly", {})
    free = info.get("frame_free")
    if result.frame_cycle:
        cycle = " &rarr; ".join(str(p) for p in result.frame_cycle)
    elif free:
        cycle = (f"none: assembled without a frame, as {len(free['clusters'])} clusters of "
                 f"{', '.join(map(str, free['clusters'])) or 0} pieces (numbered on the solution)")
    else:
        cycle = "none: pieces missing from the frame, so frame and interior were filled together"
    messages = list(result.warnings) + list(result.messages) + list(result.errors)
    page = ["<!doctype html><meta charset='utf-8'><title>jigsolve report</title>", STYLE,
            "<h1>jigsolve report</h1>",
            f"<p>{len(sol.pieces)} pieces from {len(result.sources)} images; {len(sol.rejected)} blobs rejected; "
            f"{len(sol.unplaced)} pieces unplaced; {'complete' if result.complete else 'partial'} solution.</p>",
            "<h2>Solution</h2><img src='solution.png'>" if "solution.png" in outputs else "",
            f"<h2>Frame cycle</h2><p>{cycle}</p>",
            _rounds(sol.stats.get("verification", [])),
            "<h2>Statistics</h2>" + _table((k, v) for k, v in info.items() if k != "timings"),
            "<h2>Timings (s)</h2>" + _table(result.timings.items()),
            "<h2>Messages</h2><ul>" + "".join(f"<li>{html.escape(m)}</li>" for m in messages) + "</ul>",
            "<h2>Inputs</h2><ul>" + "".join(f"<li>{html.escape(s)}</li>" for s in result.sources) + "</ul>",
            "<h2>Assembly maps</h2>" + _images(n for n in outputs if n.startswith("assembly_map")),
            "<h2>Overlays</h2>" + _images(overlays)]
    return "\n".join(page) + "\n"
