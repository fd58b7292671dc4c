"""guide.html: one self-contained page that shows a person, piece by piece, where each piece goes and how it turns.

The page holds everything it shows (the scans and the solved picture as JPEG, the outlines as SVG, the
placements as JSON) and needs no server or network: it opens from the output folder.  Tapping a piece on a
scan lights its cell in the solution, with an arrow for the turn to make (hovering previews it); tapping a
piece in the solution lights it on its scan.  A "next piece" walk goes through the assembly in the solver's
order: the frame first, around it from the top-left corner, then the interior row by row as the beam search
fills it (II-C).
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..files import jpeg_data_url

__all__ = ["GuideConfig", "turn_text", "assembly_order", "guide_data", "guide_html"]


@dataclass(frozen=True)
class GuideConfig:
    """How the guide draws its pictures.

    Parameters
    ----------
    scan_px : int
        Each scan's longer side on the page, px (the page's size grows with its square).
    solution_px : int
        Each solved puzzle's longer side on the page, px.
    jpeg_quality : int
        JPEG quality of the pictures, 1-100.
    outline_tolerance_px : float
        Outlines are simplified to within this many page pixels.
    doubt : float
        A mating dearer than this many median best scores is shown as doubtful (the assembly's ``doubt``).
    """

    scan_px: int = 1400
    solution_px: int = 1600
    jpeg_quality: int = 80
    outline_tolerance_px: float = 0.8
    doubt: float = 3.0

    def __post_init__(self) -> None:
        if not (200 <= self.scan_px <= 10_000 and 200 <= self.solution_px <= 10_000):
            raise ValueError(f"scan_px and solution_px must be 200-10000, got {self.scan_px}, {self.solution_px}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be 1-100, got {self.jpeg_quality}")
        if not (0 <= self.outline_tolerance_px <= 10 and self.doubt > 0):
            raise ValueError("outline_tolerance_px must be 0-10 and doubt positive")


def turn_text(rotation_deg: float, mirrored: bool = False) -> tuple[str, float]:
    """How a person turns a piece from the way it lies on its scan to the way it goes in the puzzle.

    Parameters
    ----------
    rotation_deg : float
        The placement's rotation, degrees clockwise on screen (:attr:`jigsolve.model.Placement.rotation_deg`).
    mirrored : bool
        The scan shows the piece's back: it is turned over first, top to bottom.

    Returns
    -------
    text : str
        For example "turn 90° clockwise"; the shorter way round.
    signed : float
        The turn in degrees, positive clockwise, in (-180, 180].
    """
    signed = (rotation_deg + 180.0) % 360.0 - 180.0
    signed = 180.0 if signed == -180.0 else signed
    deg = round(abs(signed))
    turn = "no turn" if deg < 3 else f"turn {deg}° {'clockwise' if signed > 0 else 'anticlockwise'}"
    return (f"turn it over top to bottom, then {turn}" if mirrored else turn), round(signed, 1)


def assembly_order(puzzle) -> list[int]:
    """The pieces of one puzzle in the order a person lays them: frame first, then the interior row by row.

    Parameters
    ----------
    puzzle : jigsolve.model.PuzzleSolution

    Returns
    -------
    list of int
        Piece ids: the border cells clockwise from the top-left corner (the frame cycle, II-C), then the
        other cells in row-major order (the beam search's order).
    """
    R, C = puzzle.rows, puzzle.cols
    ring = ([(0, c) for c in range(C)] + [(r, C - 1) for r in range(1, R)]
            + [(R - 1, c) for c in range(C - 2, -1, -1)] + [(r, 0) for r in range(R - 2, 0, -1)])
    rank = {cell: k for k, cell in enumerate(dict.fromkeys(ring))}
    at = {(pl.row, pl.col): pl.piece for pl in puzzle.placements}
    cells = sorted(at, key=lambda cell: (0, rank[cell]) if cell in rank else (1, cell[0], cell[1]))
    return [at[cell] for cell in cells]


def _points(outline: np.ndarray, tolerance: float) -> str:
    """An outline (page px) as the ``points`` of an SVG polygon, simplified to within ``tolerance``."""
    pts = np.asarray(outline, np.float32).reshape(-1, 1, 2)
    kept = cv2.approxPolyDP(pts, tolerance, True) if tolerance > 0 and len(pts) > 8 else pts
    return " ".join(f"{x:.1f},{y:.1f}" for x, y in np.asarray(kept).reshape(-1, 2))


def _scan_views(result, images: dict, cfg: GuideConfig) -> list[dict]:
    """Each scan as a picture and the outlines (page px) of the pieces on it."""
    from ..vision.image import fit_within

    views = []
    for i, src in enumerate(result.sources):
        img, s = fit_within(images[src], cfg.scan_px)
        pieces = [{"id": p.id, "points": _points(p.outline * s, cfg.outline_tolerance_px),
                   "centre": [round(v * s, 1) for v in p.centroid]}
                  for p in result.solution.pieces if p.source == src and p.outline is not None]
        views.append({"index": i, "name": Path(src).name, "width": img.shape[1], "height": img.shape[0],
                      "image": jpeg_data_url(img, quality=cfg.jpeg_quality), "pieces": pieces})
    return views


def _solution_view(result, images: dict, k: int, cfg: GuideConfig) -> dict:
    """Puzzle ``k`` drawn assembled, with each placed outline (page px) and its centre."""
    from ..assemble.pose import grid_pitch
    from ..assemble.render import canvas_transform, render_assembled

    pz = result.solution.puzzles[k]
    by_id = result.solution.piece_by_id()
    placements = list(pz.placements)
    pitch = grid_pitch([by_id[pl.piece] for pl in placements])
    img = render_assembled(by_id, placements, images, pz.rows, pz.cols, pitch, cfg.solution_px)
    S, _ = canvas_transform(by_id, placements, pitch, cfg.solution_px)
    pieces = []
    for pl in placements:
        p = by_id[pl.piece]
        if p.outline is None:
            continue
        M = S[:, :2] @ pl.transform[:, :2]
        t = S[:, :2] @ pl.transform[:, 2] + S[:, 2]
        page = p.outline @ M.T + t
        pieces.append({"id": p.id, "points": _points(page, cfg.outline_tolerance_px),
                       "centre": [round(float(v), 1) for v in np.asarray(p.centroid) @ M.T + t]})
    return {"index": k, "rows": pz.rows, "cols": pz.cols, "width": img.shape[1], "height": img.shape[0],
            "image": jpeg_data_url(img, quality=cfg.jpeg_quality), "pieces": pieces}


def _placements(result) -> dict[int, dict]:
    """Each piece's record for the page: its scan, and its puzzle, cell and turn, or why it has none."""
    sol = result.solution
    scan = {src: i for i, src in enumerate(result.sources)}
    rec = {p.id: {"id": p.id, "kind": p.kind, "scan": scan.get(p.source, -1), "status": "unplaced",
                  "reason": "not placed"} for p in sol.pieces}
    for k, pz in enumerate(sol.puzzles):
        for pl in pz.placements:
            text, signed = turn_text(pl.rotation_deg, pl.mirrored)
            rec[pl.piece].update(status="placed", reason="", puzzle=k, row=pl.row, col=pl.col, turn=text,
                                 turn_deg=signed)
    for u in sol.unplaced:
        if u.get("piece") in rec and rec[u["piece"]]["status"] == "unplaced":
            rec[u["piece"]]["reason"] = str(u.get("reason", "not placed"))
    for d in sol.stats.get("assembly", {}).get("doubtful", []):
        if d.get("piece") in rec and rec[d["piece"]]["status"] == "placed":
            worst = d.get("worst_mating")
            how = "a mating that cannot be" if isinstance(worst, str) else f"a mating {worst} times a typical one"
            rec[d["piece"]].update(status="doubtful", reason=f"put in the last free cell by elimination; it fits "
                                   f"its neighbours poorly ({how})")
    return rec


_BLOCKED = ", and one of them and a side placed elsewhere would fit each other better"


def _flagged_matings(result, cfg: GuideConfig) -> list[dict]:
    """The placed matings that cannot be, or cost over ``cfg.doubt`` typical matings, with the reason."""
    puzzle_of = {pl.piece: k for k, pz in enumerate(result.solution.puzzles) for pl in pz.placements}
    out = []
    for conf in result.solution.stats.get("assembly", {}).get("confidence", []):
        for m in conf.get("matings", []):
            a, b, cost = m["a"], m["b"], m.get("cost")
            if a[0] not in puzzle_of or (cost is not None and cost <= cfg.doubt):
                continue
            kind = "impossible" if cost is None else "dear"
            why = ("the two sides cannot mate (their shapes do not fit)" if cost is None else
                   f"the two sides fit poorly: {cost:g} times a typical mating"
                   + (_BLOCKED if m.get("blocked") else ""))
            out.append({"a": a[0], "b": b[0], "sides": [a[1], b[1]], "puzzle": puzzle_of[a[0]], "kind": kind,
                        "reason": why})
    return out


def guide_data(result, images: dict, cfg: GuideConfig = GuideConfig()) -> dict:
    """Everything the guide page shows, as plain JSON types.

    Parameters
    ----------
    result : jigsolve.api.Result
    images : dict of str to ndarray
        Source -> RGB scan of every input.
    cfg : GuideConfig

    Returns
    -------
    dict
        ``scans`` and ``solutions`` (pictures as data URLs, outlines in page px), ``pieces`` (id -> record),
        ``order`` (the walk), ``matings`` (the flagged ones), ``colours`` (each puzzle's, as on the assembly
        maps), ``complete``.
    """
    from . import PUZZLE_COLOURS

    sol = result.solution
    order = [pid for pz in sol.puzzles for pid in assembly_order(pz)]
    colours = [f"rgb{PUZZLE_COLOURS[k % len(PUZZLE_COLOURS)]}" for k in range(len(sol.puzzles))]
    return {"scans": _scan_views(result, images, cfg), "colours": colours,
            "solutions": [_solution_view(result, images, k, cfg) for k in range(len(sol.puzzles))],
            "pieces": {str(k): v for k, v in _placements(result).items()}, "order": order,
            "matings": _flagged_matings(result, cfg), "complete": bool(result.complete)}


def guide_html(data: dict) -> str:
    """The guide page of :func:`guide_data`'s ``data``: HTML, CSS and script in one file.

    Parameters
    ----------
    data : dict

    Returns
    -------
    str
    """
    placed = sum(1 for r in data["pieces"].values() if r["status"] != "unplaced")
    summary = (f"{placed} of {len(data['pieces'])} pieces placed in {len(data['solutions'])} "
               f"puzzle{'s' if len(data['solutions']) != 1 else ''}; "
               f"{'complete' if data['complete'] else 'partial'} solution.")
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (TEMPLATE.replace("__SUMMARY__", html.escape(summary))
            .replace("__DATA__", payload).replace("__SCRIPT__", SCRIPT).replace("__STYLE__", STYLE))


STYLE = """
body{font-family:system-ui,sans-serif;margin:0;color:#222;background:#fafafa}
header,nav,#info,section{padding:.4em 1em}
h1{font-size:1.3em;margin:.3em 0} h2{font-size:1.1em;margin:.4em 0}
nav{display:flex;flex-wrap:wrap;gap:.6em 1.5em;align-items:center;position:sticky;top:0;background:#fff;
    border-bottom:1px solid #ddd;z-index:2}
button,input,select{font-size:1em;padding:.35em .7em;min-height:2.2em}
input[type=number]{width:4.5em}
#info{min-height:2.6em;background:#fffbe0;border-bottom:1px solid #eee}
main{display:flex;flex-wrap:wrap;gap:1em}
main>section{flex:1 1 30em;min-width:0}
svg{width:100%;height:auto;display:block;background:#fff;border:1px solid #ccc;touch-action:manipulation}
polygon{fill:transparent;stroke:rgba(255,0,255,.55);stroke-width:1.5;pointer-events:all;cursor:pointer;
        vector-effect:non-scaling-stroke}
polygon.insol{stroke:rgba(60,60,60,.3);stroke-width:1}
polygon.unplaced{stroke:#ff8c00;stroke-width:3;stroke-dasharray:6 4}
polygon.doubtful{stroke:#e03030;stroke-width:3}
polygon.done{fill:rgba(0,170,60,.28)}
polygon.hover{fill:rgba(0,120,255,.3)}
polygon.lit{fill:rgba(255,225,0,.5);stroke:#d4a000;stroke-width:4}
line.impossible{stroke:#e00000;stroke-width:5;vector-effect:non-scaling-stroke}
line.dear{stroke:#ff8c00;stroke-width:4;stroke-dasharray:5 3;vector-effect:non-scaling-stroke}
path.turn{fill:none;stroke:#0050ff;stroke-width:4;vector-effect:non-scaling-stroke;pointer-events:none}
.tabs{display:flex;flex-wrap:wrap;gap:.3em;margin-bottom:.4em} .tabs button[aria-pressed=true]{background:#ffe680}
figure{margin:0 0 1em 0} figcaption{font-size:.9em;color:#555}
.key span{display:inline-block;margin-right:1em}
@media (max-width:700px){nav{gap:.4em} main>section{flex-basis:100%} h1{font-size:1.1em}}
"""

TEMPLATE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>jigsolve guide</title><style>__STYLE__</style></head>
<body>
<header><h1>jigsolve assembly guide</h1><p id="summary">__SUMMARY__ Rows and columns count from 0 at the
top-left, as in solution.json and the assembly maps.</p>
<p class="key"><span style="color:#d4a000">&#9632; chosen piece</span><span style="color:#00aa3c">&#9632; laid
already</span><span style="color:#ff8c00">&#9632; not placed</span><span style="color:#e03030">&#9632; doubtful
</span><span style="color:#0050ff">&#8635; the turn to make</span></p></header>
<nav>
 <span><button id="prev" type="button">&#9664; previous</button>
 <button id="next" type="button">next piece &#9654;</button> <span id="step">walk: not started</span></span>
 <form id="find"><label>puzzle <select id="find-puzzle"></select></label>
 <label>row <input id="find-row" type="number" min="0" value="0"></label>
 <label>column <input id="find-col" type="number" min="0" value="0"></label>
 <button type="submit">find</button></form>
</nav>
<div id="info" aria-live="polite">Tap a piece on a scan, or a piece in the solution.</div>
<main><section id="solution"><h2>Solution</h2></section>
<section id="scans"><h2>Scans</h2><div class="tabs" id="tabs"></div></section></main>
<section id="lists"></section>
<script type="application/json" id="data">__DATA__</script>
<script>__SCRIPT__</script>
</body></html>
"""

SCRIPT = r"""
const G = JSON.parse(document.getElementById('data').textContent);
const NS = 'http://www.w3.org/2000/svg';
const $ = (s, r = document) => r.querySelector(s);
let step = -1, chosen = null;

function svgView(id, v, kind) {
  const fig = document.createElement('figure'); fig.id = id;
  const svg = document.createElementNS(NS, 'svg');
  svg.setAttribute('viewBox', `0 0 ${v.width} ${v.height}`);
  const img = document.createElementNS(NS, 'image');
  img.setAttribute('href', v.image); img.setAttribute('width', v.width); img.setAttribute('height', v.height);
  svg.appendChild(img);
  for (const p of v.pieces) {
    const poly = document.createElementNS(NS, 'polygon');
    poly.setAttribute('points', p.points); poly.dataset.id = p.id;
    poly.dataset.cx = p.centre[0]; poly.dataset.cy = p.centre[1];
    const rec = G.pieces[p.id];
    if (rec.status !== 'placed') poly.classList.add(rec.status);
    if (kind === 'solution') poly.classList.add('insol');   // faint: the picture shows the seams itself
    else if (G.solutions.length > 1 && rec.status === 'placed') poly.style.stroke = G.colours[rec.puzzle];
    const t = document.createElementNS(NS, 'title');
    t.textContent = describe(rec); poly.appendChild(t);
    poly.addEventListener('click', () => choose(p.id, kind));
    poly.addEventListener('mouseenter', () => hover(p.id, true));
    poly.addEventListener('mouseleave', () => hover(p.id, false));
    svg.appendChild(poly);
  }
  const arrow = document.createElementNS(NS, 'path'); arrow.classList.add('turn');
  svg.appendChild(arrow);
  fig.appendChild(svg);
  return fig;
}

function describe(r) {
  const where = `piece ${r.id} (${r.kind}, scan ${r.scan + 1}: ${G.scans[r.scan] ? G.scans[r.scan].name : '?'})`;
  if (r.status === 'unplaced') return `${where} is not placed: ${r.reason}.`;
  const pz = G.solutions.length > 1 ? `puzzle ${r.puzzle + 1}, ` : '';
  const doubt = r.status === 'doubtful' ? ` Doubtful: ${r.reason}.` : '';
  return `${where} goes to ${pz}row ${r.row}, column ${r.col}; ${r.turn}.${doubt}`;
}

function drawTurn(svg, poly, deg) {
  const arrow = $('path.turn', svg);
  if (!poly || deg === undefined || Math.abs(deg) < 3) { arrow.setAttribute('d', ''); return; }
  const b = poly.getBBox(), cx = +poly.dataset.cx, cy = +poly.dataset.cy;
  const r = 0.42 * Math.min(b.width, b.height), a0 = -Math.PI / 2, a1 = a0 + deg * Math.PI / 180;
  const x0 = cx + r * Math.cos(a0), y0 = cy + r * Math.sin(a0), x1 = cx + r * Math.cos(a1), y1 = cy + r * Math.sin(a1);
  const big = Math.abs(deg) > 180 ? 1 : 0, sweep = deg > 0 ? 1 : 0;
  // the head: two strokes back from the end, along the arc's tangent
  const tx = -Math.sin(a1) * (deg > 0 ? 1 : -1), ty = Math.cos(a1) * (deg > 0 ? 1 : -1), h = 0.35 * r;
  const hx = x1 - tx * h, hy = y1 - ty * h, nx = -ty * h * 0.6, ny = tx * h * 0.6;
  arrow.setAttribute('d', `M${x0},${y0} A${r},${r} 0 ${big} ${sweep} ${x1},${y1} ` +
                          `M${hx + nx},${hy + ny} L${x1},${y1} L${hx - nx},${hy - ny}`);
}

function hover(id, on) {
  // a preview under the pointer: the piece in both views, nothing else changed
  document.querySelectorAll(`polygon[data-id="${id}"]`).forEach(p => p.classList.toggle('hover', on));
}

function showScan(i) {
  G.scans.forEach((s, k) => {
    $(`#scan-${k}`).hidden = k !== i;
    $(`#tab-${k}`).setAttribute('aria-pressed', String(k === i));
  });
}

function choose(id, from) {
  chosen = id;
  const r = G.pieces[id];
  document.querySelectorAll('polygon.lit').forEach(p => p.classList.remove('lit'));
  document.querySelectorAll('path.turn').forEach(a => a.setAttribute('d', ''));
  const onScan = $(`#scan-${r.scan} polygon[data-id="${id}"]`);
  const inSol = r.puzzle !== undefined ? $(`#sol-${r.puzzle} polygon[data-id="${id}"]`) : null;
  if (r.scan >= 0) showScan(r.scan);
  for (const p of [onScan, inSol]) if (p) p.classList.add('lit');
  if (onScan) drawTurn(onScan.ownerSVGElement, onScan, r.turn_deg);
  if (inSol) drawTurn(inSol.ownerSVGElement, inSol, r.turn_deg);
  $('#info').textContent = describe(r);
  const other = from === 'scan' ? inSol : onScan;
  if (other && other.scrollIntoView) other.scrollIntoView({block: 'nearest', inline: 'nearest'});
}

function walk(d) {
  if (!G.order.length) return;
  step = Math.max(0, Math.min(G.order.length - 1, step + d));
  G.order.forEach((id, k) => document.querySelectorAll(`polygon[data-id="${id}"]`)
    .forEach(p => p.classList.toggle('done', k < step)));
  const r = G.pieces[G.order[step]], s = G.solutions[r.puzzle];
  const frame = r.row === 0 || r.col === 0 || r.row === s.rows - 1 || r.col === s.cols - 1;
  $('#step').textContent = `step ${step + 1} of ${G.order.length} (` +
    (G.solutions.length > 1 ? `puzzle ${r.puzzle + 1}, ` : '') + (frame ? 'frame)' : 'interior)');
  choose(G.order[step], 'walk');
}

function find(ev) {
  ev.preventDefault();
  const k = +$('#find-puzzle').value, row = +$('#find-row').value, col = +$('#find-col').value;
  const hit = Object.values(G.pieces).find(r => r.puzzle === k && r.row === row && r.col === col);
  if (hit) choose(hit.id, 'find');
  else $('#info').textContent = `No piece is placed in puzzle ${k + 1}, row ${row}, column ${col}.`;
}

function lists() {
  const out = $('#lists');
  const un = Object.values(G.pieces).filter(r => r.status !== 'placed');
  const add = (title, items) => {
    if (!items.length) return;
    const h = document.createElement('h2'); h.textContent = title; out.appendChild(h);
    const ul = document.createElement('ul'); out.appendChild(ul);
    for (const [text, id] of items) {
      const li = document.createElement('li'); li.textContent = text;
      if (id !== undefined) { li.style.cursor = 'pointer'; li.addEventListener('click', () => choose(id, 'list')); }
      ul.appendChild(li);
    }
  };
  add('Not placed, or doubtful', un.map(r => [describe(r), r.id]));
  add('Matings that cannot be, or fit poorly', G.matings.map(m =>
    [`pieces ${m.a} and ${m.b} (sides ${m.sides[0]} and ${m.sides[1]}): ${m.reason}.`, m.a]));
}

function flagMatings() {
  for (const m of G.matings) {
    const svg = $(`#sol-${m.puzzle} svg`), pa = $(`polygon[data-id="${m.a}"]`, svg),
          pb = $(`polygon[data-id="${m.b}"]`, svg);
    if (!pa || !pb) continue;
    const line = document.createElementNS(NS, 'line');
    line.setAttribute('x1', pa.dataset.cx); line.setAttribute('y1', pa.dataset.cy);
    line.setAttribute('x2', pb.dataset.cx); line.setAttribute('y2', pb.dataset.cy);
    line.classList.add(m.kind);
    const t = document.createElementNS(NS, 'title'); t.textContent = m.reason; line.appendChild(t);
    svg.insertBefore(line, $('path.turn', svg));
  }
}

G.solutions.forEach((s, k) => {
  const fig = svgView(`sol-${k}`, s, 'solution');
  const cap = document.createElement('figcaption');
  cap.textContent = `puzzle ${k + 1}: ${s.rows} x ${s.cols}`; fig.appendChild(cap);
  $('#solution').appendChild(fig);
  const o = document.createElement('option'); o.value = k; o.textContent = k + 1; $('#find-puzzle').appendChild(o);
});
if (!G.solutions.length) $('#solution').appendChild(document.createTextNode('Nothing was placed.'));
G.scans.forEach((s, i) => {
  const b = document.createElement('button'); b.type = 'button'; b.id = `tab-${i}`; b.textContent = s.name;
  b.addEventListener('click', () => showScan(i)); $('#tabs').appendChild(b);
  const fig = svgView(`scan-${i}`, s, 'scan');
  $('#scans').appendChild(fig);
});
if (G.scans.length) showScan(0);
flagMatings(); lists();
$('#next').addEventListener('click', () => walk(1));
$('#prev').addEventListener('click', () => walk(-1));
$('#find').addEventListener('submit', find);
"""
