"""Cheap pre-filters on side pairs (Burdea & Wolfson, II-B: tab against blank, lengths).

Only a tab can mate a blank (flat sides never mate); two mating sides have
nearly the same arclength and the tab sticks out about as far as the blank
goes in.  Both measures are in pixels, compared relative to the sides' mean
length; the thresholds leave a margin over the differences measured on true
mates: none is removed on simulated scans (``benchmarks/matching.py``), and
on the real toystory-48, with rounded cardboard corners, its solved matings
differ by up to 6.8 % in length and 2.4 % in depth (5 % had cut true mates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ..config import check_numbers


@dataclass(frozen=True)
class PrefilterConfig:
    """The cheap pre-filters of II-B 7: sides whose lengths or depths differ by more than these fractions of the
    mean side are not scored."""

    max_length_difference: float = 0.12  # |L_a - L_b| / mean L
    max_depth_difference: float = 0.08   # |depth_a - depth_b| / mean L
    # A side that also bulges the other way across its chord, by at least this fraction of its depth, is
    # matched both as a tab and as a blank: a blank whose shoulders stick out farther than its hollow goes
    # in is classed tab by its farthest point.  0 or above 1: never.
    either_kind_ratio: float = 0.7

    def __post_init__(self) -> None:
        check_numbers(self)


def side_descriptors(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arclength and depth (farthest distance from the chord), px, of sides (K, n, 2).

    Parameters
    ----------
    points : ndarray (K, n, 2)
        K sides of n samples.

    Returns
    -------
    (arclength, depth) : (ndarray (K,), ndarray (K,))
    """
    arclength = np.linalg.norm(np.diff(points, axis=1), axis=2).sum(axis=1)
    a, b = points[:, 0], points[:, -1]
    chord = b - a
    L = np.maximum(np.linalg.norm(chord, axis=1), 1e-12)
    normal = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / L[:, None]
    depth = np.abs(((points - a[:, None, :]) * normal[:, None, :]).sum(axis=2)).max(axis=1)
    return arclength, depth


def counter_depth(points: np.ndarray) -> np.ndarray:
    """How far sides (K, n, 2) stray from their chord on the side away from their farthest point, px.

    A plain tab or blank stays on one side of its chord (0); a blank with
    shoulders that stick out (or a tab with a hollow beside its neck) goes
    both ways.
    """
    a, b = points[:, 0], points[:, -1]
    chord = b - a
    L = np.maximum(np.linalg.norm(chord, axis=1), 1e-12)
    normal = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / L[:, None]
    dev = ((points - a[:, None, :]) * normal[:, None, :]).sum(axis=2)
    sign = np.sign(dev[np.arange(len(dev)), np.abs(dev).argmax(axis=1)])
    return np.maximum(-(sign[:, None] * dev).min(axis=1), 0.0)


def either_kind(depth: np.ndarray, counter: np.ndarray, cfg: PrefilterConfig = PrefilterConfig()) -> np.ndarray:
    """(K,) bool: the sides to match both as a tab and as a blank (see ``PrefilterConfig.either_kind_ratio``)."""
    r = cfg.either_kind_ratio
    if not 0 < r <= 1:
        return np.zeros(len(depth), bool)
    return counter >= r * np.maximum(depth, 1e-12)


def compatible(table, tabs: np.ndarray, blanks: np.ndarray, cfg: PrefilterConfig = PrefilterConfig()) -> np.ndarray:
    """(len(tabs), len(blanks)) bool: the pairs worth scoring.

    Parameters
    ----------
    table : SideTable
        Every tab and blank side's descriptors.
    tabs, blanks : ndarray of int
        Rows of ``table``.
    cfg : PrefilterConfig

    Returns
    -------
    ndarray (len(tabs), len(blanks)) of bool
        Different pieces, lengths and depths within the pre-filters' fractions of the mean side.
    """
    la, lb = table.arclength[tabs][:, None], table.arclength[blanks][None, :]
    mean = 0.5 * (la + lb)
    ok = np.abs(la - lb) <= cfg.max_length_difference * mean
    da, db = table.depth[tabs][:, None], table.depth[blanks][None, :]
    return ok & (np.abs(da - db) <= cfg.max_depth_difference * mean)
