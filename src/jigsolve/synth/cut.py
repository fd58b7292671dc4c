"""Cutting a rectangular puzzle into classic tab-and-blank pieces.

All geometry here is in *cell units*: one grid cell is 1 x 1, x to the right,
y down, the puzzle's top-left corner at (0, 0).  The scan simulator scales it
to pixels and the SVG writer to millimetres.

Every inner side is a smooth curve (a cubic interpolating spline through a
jittered classic tab outline); outer sides are straight, so frame pieces can
be told by their straight sides as in Burdea & Wolfson, II-B 6.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import Point, Polygon


@dataclass(frozen=True)
class CutConfig:
    """Parameters of the cut, in fractions of a side's length.

    Ranges are (low, high) of uniform draws; ``similar`` shrinks every random
    spread to ``similar_spread`` of itself around the middle of the range
    (the paper's "visually quite similar shapes", the hard case).  ``template``
    cuts every inner side from one drawn shape on an unjittered grid, its tab
    and blank alternating like a chessboard, as a die-cut "grid style" puzzle:
    the shapes then tell nothing but which kinds can mate.
    """

    rows: int = 8
    cols: int = 13
    similar: bool = False
    template: bool = False
    similar_spread: float = 0.08
    corner_jitter: float = 0.05       # grid-corner displacement, cell units
    wave: float = 0.018               # amplitude of the wavy cut line
    tab_center: tuple[float, float] = (0.42, 0.58)
    neck_half_width: tuple[float, float] = (0.07, 0.09)
    head_radius: tuple[float, float] = (0.115, 0.135)
    head_height: tuple[float, float] = (0.175, 0.205)   # height of the head's centre
    skew: tuple[float, float] = (-0.03, 0.03)            # head shift along the side
    max_redraws: int = 50

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise ValueError(f"rows and cols must be at least 1, got {self.rows} x {self.cols}")
        if self.rows * self.cols < 2:
            raise ValueError("a puzzle needs at least 2 pieces")


@dataclass(frozen=True)
class TabParams:
    """Shape of one inner side; ``sign`` +1 bulges to the left of the side's direction (on screen)."""

    sign: int
    center: float
    neck: float
    radius: float
    height: float
    skew: float
    wave1: float
    wave2: float


def _draw(rng: np.random.Generator, lo_hi: tuple[float, float], spread: float) -> float:
    lo, hi = lo_hi
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * spread
    return float(rng.uniform(mid - half, mid + half))


def draw_tab(rng: np.random.Generator, cfg: CutConfig) -> TabParams:
    """Draw the random shape of one inner side."""
    spread = cfg.similar_spread if cfg.similar else 1.0
    return TabParams(
        sign=int(rng.choice([-1, 1])),
        center=_draw(rng, cfg.tab_center, spread),
        neck=_draw(rng, cfg.neck_half_width, spread),
        radius=_draw(rng, cfg.head_radius, spread),
        height=_draw(rng, cfg.head_height, spread),
        skew=_draw(rng, cfg.skew, spread),
        wave1=_draw(rng, (-cfg.wave, cfg.wave), spread),
        wave2=_draw(rng, (-cfg.wave, cfg.wave), spread),
    )


def tab_control_points(t: TabParams) -> np.ndarray:
    """Control points (u along the side, v across it) of a classic tab, v >= 0 up to ``sign``."""
    c, n, r, h, k = t.center, t.neck, t.radius, t.height, t.skew
    head = [(c + k + r * np.cos(a), h + r * np.sin(a)) for a in np.radians([235, 180, 125, 90, 55, 0, -55])]
    # Angles run from the left neck over the top of the head to the right neck.
    # The wave points sit halfway to the shoulders, and two more points just off each
    # corner pin the cut's direction there, so the spline cannot overshoot and every
    # corner stays close to a right angle, as on a real piece.
    s0, s1 = c - n - 0.07, c + n + 0.07
    pts = [
        (0.0, 0.0),
        (0.05, 0.2 * t.wave1),
        (0.5 * s0, t.wave1),
        (s0, 0.006),
        (c - n, 0.045),
        *head,
        (c + n, 0.045),
        (s1, 0.006),
        (0.5 * (1 + s1), t.wave2),
        (0.95, 0.2 * t.wave2),
        (1.0, 0.0),
    ]
    arr = np.array(pts)
    arr[:, 1] *= t.sign
    return arr


class Cut:
    """A cut puzzle: jittered grid corners and one curve per side.

    Parameters
    ----------
    cfg : CutConfig
    rng : numpy.random.Generator
    """

    def __init__(self, cfg: CutConfig, rng: np.random.Generator):
        self.cfg = cfg
        self._edge_cache: dict = {}
        R, C = cfg.rows, cfg.cols
        spread = cfg.similar_spread if cfg.similar else 1.0
        j = 0.0 if cfg.template else cfg.corner_jitter * spread
        gx, gy = np.meshgrid(np.arange(C + 1, dtype=float), np.arange(R + 1, dtype=float))
        dx = rng.uniform(-j, j, gx.shape)
        dy = rng.uniform(-j, j, gy.shape)
        dx[:, [0, C]] = 0.0  # left and right frame stay straight
        dy[[0, R], :] = 0.0  # top and bottom frame stay straight
        self.grid = np.stack([gx + dx, gy + dy], axis=-1)  # (R+1, C+1, 2)
        # Inner horizontal sides: between rows i-1 and i, i = 1..R-1, running left to right.
        self.h_tabs: dict[tuple[int, int], TabParams] = {}
        # Inner vertical sides: between cols j-1 and j, j = 1..C-1, running top to bottom.
        self.v_tabs: dict[tuple[int, int], TabParams] = {}
        self._draw_sides(rng)
        # Redraw any side whose tabs make a piece self-intersect (rare).
        for _ in range(cfg.max_redraws):
            bad = [(r, c) for r in range(R) for c in range(C) if not self.piece_polygon(r, c).is_valid]
            if not bad:
                break
            if cfg.template:   # one shape for all: draw it again
                self._draw_sides(rng)
            else:
                for r, c in bad:
                    for key, store in (((r, c), self.h_tabs), ((r + 1, c), self.h_tabs),
                                       ((r, c), self.v_tabs), ((r, c + 1), self.v_tabs)):
                        if key in store:
                            store[key] = draw_tab(rng, cfg)
            self._edge_cache.clear()
        else:
            raise RuntimeError("could not draw a valid cut; loosen the tab parameters")

    def _draw_sides(self, rng: np.random.Generator) -> None:
        """Draw every inner side: each its own shape, or (template) one shape, signs alternating."""
        R, C, cfg = self.cfg.rows, self.cfg.cols, self.cfg
        base = draw_tab(rng, cfg) if cfg.template else None
        for store, keys in ((self.h_tabs, [(i, j) for i in range(1, R) for j in range(C)]),
                            (self.v_tabs, [(i, j) for i in range(R) for j in range(1, C)])):
            for i, j in keys:
                store[(i, j)] = draw_tab(rng, cfg) if base is None else replace(base, sign=1 - 2 * ((i + j) % 2))

    # -- sides -------------------------------------------------------------

    def side_curve(self, key: tuple[str, int, int], samples: int = 400) -> np.ndarray:
        """Points of one grid side in its natural direction, cell units.

        Parameters
        ----------
        key : (str, int, int)
            ('h', i, j) for the horizontal side on grid row i from grid column j
            to j + 1, or ('v', i, j) for the vertical side on grid column j from
            grid row i to i + 1.
        samples : int
            Points along the side.

        Returns
        -------
        ndarray
            (samples, 2) points, x then y.
        """
        ck = (key, samples)
        if ck in self._edge_cache:
            return self._edge_cache[ck]
        kind, i, j = key
        if kind == "h":
            p0, p1, tab = self.grid[i, j], self.grid[i, j + 1], self.h_tabs.get((i, j))
        else:
            p0, p1, tab = self.grid[i, j], self.grid[i + 1, j], self.v_tabs.get((i, j))
        if tab is None:  # frame side: straight
            s = np.linspace(0.0, 1.0, max(2, samples // 8))[:, None]
            pts = p0 + s * (p1 - p0)
        else:
            from scipy.interpolate import splev, splprep   # here: importing it costs every CLI call 0.5 s

            cp = tab_control_points(tab)
            tck, _ = splprep([cp[:, 0], cp[:, 1]], s=0, k=3)
            u, v = splev(np.linspace(0, 1, samples), tck)
            e = p1 - p0
            nrm = np.array([e[1], -e[0]])  # left of the direction, on screen (y down)
            pts = p0 + np.outer(u, e) + np.outer(v, nrm)
            pts[0], pts[-1] = p0, p1
        self._edge_cache[ck] = pts
        return pts

    def piece_side_keys(self, r: int, c: int) -> list[tuple[tuple[str, int, int], bool]]:
        """The four sides of a cell in piece order left, bottom, right, top.

        Parameters
        ----------
        r, c : int
            The cell's row and column.

        Returns
        -------
        list of (key, bool)
            Each side's key (see :meth:`side_curve`) and whether the piece runs it backwards.
        """
        return [
            (("v", r, c), False),        # left: TL -> BL
            (("h", r + 1, c), False),    # bottom: BL -> BR
            (("v", r, c + 1), True),     # right: BR -> TR
            (("h", r, c), True),         # top: TR -> TL
        ]

    def piece_corners(self, r: int, c: int) -> np.ndarray:
        """Corners of a cell: top-left, bottom-left, bottom-right, top-right.

        Parameters
        ----------
        r, c : int
            The cell's row and column.

        Returns
        -------
        ndarray
            (4, 2) corners, cell units.
        """
        g = self.grid
        return np.array([g[r, c], g[r + 1, c], g[r + 1, c + 1], g[r, c + 1]])

    def piece_sides(self, r: int, c: int, samples: int = 400) -> list[np.ndarray]:
        """The four side curves of a cell, each from corner k to corner k + 1.

        Parameters
        ----------
        r, c : int
            The cell's row and column.
        samples : int
            Points per side.

        Returns
        -------
        list of ndarray
            Four (samples, 2) arrays, cell units.
        """
        out = []
        for key, rev in self.piece_side_keys(r, c):
            pts = self.side_curve(key, samples)
            out.append(pts[::-1] if rev else pts)
        return out

    def piece_outline(self, r: int, c: int, samples: int = 400) -> np.ndarray:
        """Closed outline of a cell, starting at its top-left corner.

        Parameters
        ----------
        r, c : int
            The cell's row and column.
        samples : int
            Points per side.

        Returns
        -------
        ndarray
            (4 * (samples - 1), 2) points, cell units; the first is not repeated.
        """
        return np.concatenate([s[:-1] for s in self.piece_sides(r, c, samples)])

    def piece_polygon(self, r: int, c: int, samples: int = 120) -> Polygon:
        """The outline of a cell as a shapely polygon.

        Parameters
        ----------
        r, c : int
            The cell's row and column.
        samples : int
            Points per side.

        Returns
        -------
        shapely.Polygon
        """
        return Polygon(self.piece_outline(r, c, samples))

    def side_kinds(self, r: int, c: int) -> list[str]:
        """Class of each side of a cell.

        Parameters
        ----------
        r, c : int
            The cell's row and column.

        Returns
        -------
        list of str
            'flat', 'tab' or 'blank', in piece order.
        """
        corners = self.piece_corners(r, c)
        body = Polygon(corners)
        kinds = []
        for k, pts in enumerate(self.piece_sides(r, c, 200)):
            a, b = corners[k], corners[(k + 1) % 4]
            e = (b - a) / np.linalg.norm(b - a)
            dev = (pts - a) @ np.array([-e[1], e[0]])
            m = int(np.argmax(np.abs(dev)))
            if abs(dev[m]) < 0.05:
                kinds.append("flat")
            else:
                kinds.append("blank" if body.contains(Point(pts[m])) else "tab")
        return kinds

    @property
    def cells(self) -> list[tuple[int, int]]:
        return [(r, c) for r in range(self.cfg.rows) for c in range(self.cfg.cols)]

    def svg_paths(self, scale: float, offset: tuple[float, float] = (0.0, 0.0), samples: int = 120) -> list[str]:
        """Every cut line once, as SVG path data.

        Parameters
        ----------
        scale : float
            Units per cell (e.g. mm per cell).
        offset : (float, float)
            Added to every point after scaling.
        samples : int
            Points per side.

        Returns
        -------
        list of str
            One path's ``d`` attribute per cut line and one for the border.
        """
        R, C = self.cfg.rows, self.cfg.cols
        keys = ([("h", i, j) for i in range(1, R) for j in range(C)]
                + [("v", i, j) for i in range(R) for j in range(1, C)])
        ox, oy = offset
        paths = []
        for key in keys:
            pts = self.side_curve(key, samples) * scale + (ox, oy)
            paths.append("M " + " L ".join(f"{x:.3f},{y:.3f}" for x, y in pts))
        w, h = C * scale, R * scale
        paths.append(f"M {ox:.3f},{oy:.3f} L {ox + w:.3f},{oy:.3f} L {ox + w:.3f},{oy + h:.3f} "
                     f"L {ox:.3f},{oy + h:.3f} Z")
        return paths

