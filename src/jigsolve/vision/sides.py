"""The four sides of a piece (Burdea & Wolfson, II-B 5-6).

The boundary is split at the breakpoints into four sides, counter-clockwise
on screen; each is classified as flat (a frame side), tab or blank, and
resampled at equal arclength for matching.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .contour import resample_open
from ..config import check_numbers


@dataclass(frozen=True)
class SideConfig:
    """How sides are sampled (``samples`` points at equal arclength) and when one is flat."""

    samples: int = 64              # points per side, at equal arclength
    flat_deviation: float = 0.08   # a side whose farthest point is within this fraction of its chord is flat

    def __post_init__(self) -> None:
        check_numbers(self, positive=("flat_deviation",))
        if not (isinstance(self.samples, int) and self.samples >= 8):
            raise ValueError(f"SideConfig.samples must be a whole number of at least 8, got {self.samples!r}")


def split_sides(points: np.ndarray, index: np.ndarray) -> list[np.ndarray]:
    """The four stretches of a closed boundary between consecutive breakpoints, ends included.

    Parameters
    ----------
    points : ndarray (n, 2)
        The closed boundary.
    index : ndarray (4,)
        The breakpoints' indices into ``points``, in boundary order.

    Returns
    -------
    list of ndarray
        Side k from breakpoint k to breakpoint k + 1.
    """
    n = len(points)
    out = []
    for k in range(4):
        a, b = int(index[k]), int(index[(k + 1) % 4])
        idx = np.arange(a, b + 1) if b > a else np.concatenate([np.arange(a, n), np.arange(0, b + 1)])
        out.append(points[idx])
    return out


def classify_side(side: np.ndarray, quad: np.ndarray, cfg: SideConfig = SideConfig()) -> str:
    """'flat', 'tab' or 'blank' for one side, given the corner quadrilateral of the piece.

    A side is flat when no point strays more than ``cfg.flat_deviation`` of
    its chord from the chord; otherwise it is a tab when its farthest point
    lies outside the corner quadrilateral, a blank when inside.

    Parameters
    ----------
    side : ndarray (n, 2)
        The side's boundary points, from its first corner to its second.
    quad : ndarray (4, 2)
        The piece's four corners.
    cfg : SideConfig

    Returns
    -------
    {'flat', 'tab', 'blank'}
    """
    a, b = side[0], side[-1]
    chord = b - a
    L = float(np.linalg.norm(chord))
    if L == 0:
        raise ValueError("side of zero length")
    normal = np.array([-chord[1], chord[0]]) / L
    dev = (side - a) @ normal
    m = int(np.argmax(np.abs(dev)))
    if abs(dev[m]) < cfg.flat_deviation * L:
        return "flat"
    inside = cv2.pointPolygonTest(quad.astype(np.float32).reshape(-1, 1, 2), tuple(map(float, side[m])), False)
    return "blank" if inside > 0 else "tab"


def side_arclength(side: np.ndarray) -> float:
    """The length of an open polyline (n, 2), in its pixels."""
    return float(np.linalg.norm(np.diff(side, axis=0), axis=1).sum())


def resample_side(side: np.ndarray, cfg: SideConfig = SideConfig()) -> np.ndarray:
    """A side resampled at ``cfg.samples`` points of equal arclength."""
    return resample_open(side, cfg.samples)


def front_view_sides(piece) -> list:
    """The sides of a piece as seen from its front, counter-clockwise on screen.

    For a piece scanned from the front these are its sides.  For a back scan
    (``piece.back``) the outline is mirrored (x -> -x in the piece frame),
    which reverses the turning sense, so the sides are taken in reverse order
    and each is reversed: front side j is the mirror of scanned side 3 - j.

    Parameters
    ----------
    piece : Piece

    Returns
    -------
    list of Side
        Four, in the front's counter-clockwise order.
    """
    from ..model import Side

    if not piece.back:
        return list(piece.sides)
    out = []
    for s in reversed(piece.sides):
        pts = None if s.points is None else (s.points * np.array([-1.0, 1.0]))[::-1]
        out.append(Side(s.kind, points=pts, arclength=s.arclength,
                        colours=None if s.colours is None else s.colours[::-1],
                        strip=None if s.strip is None else s.strip[::-1]))
    return out
