"""The pieces' drop shadow in a photo, found and taken off their outlines.

Beyond the paper, whose scans were lit from above.  A phone photo lit from
one side shows, beside every piece, a band darker than the board and of its
hue: the shadow the card casts, and its cut edge seen at a slant.  The
segmentation keeps that band (it differs from the board), so every piece
comes out fattened towards one side: on owl-300 by 6-7 px along -x, which
widens the tabs and narrows the blanks of the sides facing up and down, and
those then mate nothing.  The band is the piece's silhouette swept along one
vector ``v``, the same for the whole photo; the observed silhouette ``A`` is
then ``T + [0, 1] v`` of the true one ``T``, and ``A ∩ (A - v)`` gives ``T``
back wherever the piece is wider than ``v`` (every tab and blank is).

``v`` is measured from the photo itself: shifting the silhouette by a
probe along each direction strips a rim, and along the shadow's direction
that rim is mostly shadow-coloured (on owl-300 0.70 of it, against 0.26 in
the median direction); the length is where the next pixel's rim stops being
so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.affinity import translate
from shapely.geometry import Polygon

from ..config import check_numbers
from .contour import signed_area
from .segment import is_scanner_lid


@dataclass(frozen=True)
class ShadowConfig:
    """How a photo's drop shadow is found; lengths in pixels, colours in CIELAB units."""

    enabled: bool = True
    probe: float = 3.0           # the shift each direction is probed with, px
    min_share: float = 0.5       # a shadow: the rim stripped along its direction is at least this share
    min_lift: float = 0.3        # ... shadow-coloured, and this much more than along the median direction
    max_length: int = 20         # the longest shadow looked for, px
    min_length: int = 3          # a shorter one is within the outline's own blur: left
    hue: float = 8.0             # shadow-coloured: within this a*b* distance of the board (or half its chroma)
    darkest: float = 0.25        # ... and its lightness between these fractions of the board's: black print
    palest: float = 0.85         # is darker, the board's own shading paler
    min_board_lightness: float = 40.0  # no shadow shows on a darker board (on black, dark print looked like one)

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("max_length", "min_length"), positive=("probe",))
        if not 0 <= self.darkest < self.palest <= 1:
            raise ValueError(f"ShadowConfig: need 0 <= darkest < palest <= 1, got {self.darkest}, {self.palest}")


def shadow_coloured(lab: np.ndarray, background: np.ndarray, cfg: ShadowConfig = ShadowConfig()) -> np.ndarray:
    """Pixels of the board's hue, darker than it but not black.

    Parameters
    ----------
    lab : ndarray (h, w, 3) float
        The photo in CIELAB (L 0-100).
    background : ndarray (3,)
        The board's colour, CIELAB.
    cfg : ShadowConfig

    Returns
    -------
    ndarray (h, w) bool
    """
    chroma = float(np.hypot(background[1], background[2]))
    d_ab = np.hypot(lab[..., 1] - background[1], lab[..., 2] - background[2])
    L = lab[..., 0]
    return (d_ab < max(cfg.hue, 0.5 * chroma)) & (L > cfg.darkest * background[0]) & (L < cfg.palest * background[0])


def stripped(mask: np.ndarray, v: tuple[float, float]) -> np.ndarray:
    """The pixels of ``mask`` whose pixel ``v`` (dx, dy; rounded to whole pixels) further on is outside it:
    what ``A ∩ (A - v)`` takes off."""
    dx, dy = int(round(v[0])), int(round(v[1]))
    h, w = mask.shape
    ahead = np.zeros_like(mask)
    ahead[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)] = \
        mask[max(0, dy):h - max(0, -dy), max(0, dx):w - max(0, -dx)]
    return mask & ~ahead


def _share(rim: np.ndarray, shade: np.ndarray) -> float:
    n = int(rim.sum())
    return float((rim & shade).sum()) / n if n else 0.0


COMPASS = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))   # whole-pixel steps


def _length(mask: np.ndarray, inside: np.ndarray, step: tuple[int, int], level: float, most: int) -> int:
    """How many ``step``s the shadow runs: while each further step's rim is at least ``level`` shadow."""
    before = stripped(mask, step)
    if _share(before, inside) < level:
        return 0
    length = 1
    for t in range(2, most + 1):
        now = stripped(mask, (t * step[0], t * step[1]))
        if _share(now & ~before, inside) < level:
            break
        length, before = t, now
    return length


def shadow_vector(mask: np.ndarray, shade: np.ndarray, cfg: ShadowConfig = ShadowConfig()) -> tuple[float, float]:
    """The vector along which the pieces' shadow sweeps their silhouette, px; (0, 0) when there is none.

    The direction is the compass step whose rim is most shadow-coloured; the length is counted in whole steps
    (rounding a slanted step to pixels would add rims of other sides), then the same along the perpendicular
    step on the shadow's side, if any.

    Parameters
    ----------
    mask : ndarray (h, w) bool
        The pieces as segmented (shadow included).
    shade : ndarray (h, w) bool
        :func:`shadow_coloured` pixels.
    cfg : ShadowConfig

    Returns
    -------
    (dx, dy) : (float, float)
    """
    inside = shade & mask
    probe = max(1, int(round(cfg.probe)))
    shares = np.array([_share(stripped(mask, (probe * dx, probe * dy)), inside) for dx, dy in COMPASS])
    k = int(np.argmax(shares))
    base = float(np.median(shares))
    if shares[k] < cfg.min_share or shares[k] < base + cfg.min_lift:
        return 0.0, 0.0
    level = max(cfg.min_share, 0.5 * (shares[k] + base))
    step = COMPASS[k]
    length = _length(mask, inside, step, level, cfg.max_length)
    if length < cfg.min_length:
        return 0.0, 0.0
    v = np.array(step, float) * length
    side = COMPASS[(k + 2) % 8] if shares[(k + 1) % 8] >= shares[(k - 1) % 8] else COMPASS[(k - 2) % 8]
    across = _length(mask, inside, side, level, length)
    if across >= cfg.min_length:
        v += np.array(side, float) * across
    return float(v[0]), float(v[1])


def without_shadow(boundary: np.ndarray, v: tuple[float, float]) -> np.ndarray:
    """A closed outline less its shadow: ``A ∩ (A - v)``, its largest part, in the outline's own orientation.

    Parameters
    ----------
    boundary : ndarray (n, 2)
        The outline as segmented, px.
    v : (float, float)
        :func:`shadow_vector`.

    Returns
    -------
    ndarray (m, 2)
        The outline; the input itself when ``v`` is zero or nothing sensible is left.
    """
    if not (v[0] or v[1]) or len(boundary) < 4:
        return boundary
    a = Polygon(boundary).buffer(0)
    t = a.intersection(translate(a, -v[0], -v[1]))
    parts = [g for g in getattr(t, "geoms", [t]) if g.geom_type == "Polygon" and not g.is_empty]
    if not parts:
        return boundary
    out = np.asarray(max(parts, key=lambda g: g.area).exterior.coords)[:-1]
    if len(out) < 4:
        return boundary
    return out[::-1] if np.sign(signed_area(out)) != np.sign(signed_area(boundary)) else out


def scan_shadow(seg, cfg: ShadowConfig = ShadowConfig()) -> tuple[float, float]:
    """:func:`shadow_vector` of a segmented scan (:class:`jigsolve.vision.segment.Segmentation`); (0, 0) when
    ``cfg.enabled`` is off, no piece was found, or the board is a scanner lid (whose shadow the segmentation
    already leaves out) or too dark to show a shadow."""
    if not cfg.enabled or seg.background[0] < cfg.min_board_lightness or is_scanner_lid(seg.background):
        return 0.0, 0.0
    rows, cols = np.flatnonzero(seg.labels.any(axis=1)), np.flatnonzero(seg.labels.any(axis=0))
    if not len(rows):
        return 0.0, 0.0
    pad = cfg.max_length + 2
    y0, x0 = max(0, rows[0] - pad), max(0, cols[0] - pad)
    y1, x1 = rows[-1] + pad + 1, cols[-1] + pad + 1
    mask = seg.labels[y0:y1, x0:x1] > 0
    return shadow_vector(mask, shadow_coloured(seg.lab[y0:y1, x0:x1], seg.background, cfg), cfg)
