"""Cheap pre-filters on side pairs (Burdea & Wolfson, II-B: tab against blank, lengths).

Only a tab can mate a blank (flat sides never mate); two mating sides span
nearly the same distance between their corners (the chord) and the tab
sticks out about as far as the blank goes in.  Both measures are in pixels,
the chords compared relative to their mean, the depths relative to the
sides' mean arclength.  The chord, not the
arclength, is compared because an outline that frays into print of the
board's colour gains length there, and its corners do not move.  The
thresholds leave a margin over the differences measured on true mates
(``benchmarks/matching.py`` on simulated scans, and docs/benchmarks.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from ..config import check_numbers


@dataclass(frozen=True)
class PrefilterConfig:
    """The cheap pre-filters of II-B 7: sides whose chords or depths differ by more than these fractions of the
    mean side are not scored."""

    max_length_difference: float = 0.12  # |chord_a - chord_b| / mean chord
    max_depth_difference: float = 0.08   # |depth_a - depth_b| / mean L
    # A side that also bulges the other way across its chord, by at least this fraction of its depth, is
    # matched both as a tab and as a blank: a blank whose shoulders stick out farther than its hollow goes
    # in is classed tab by its farthest point.  0 or above 1: never.
    either_kind_ratio: float = 0.7
    # Two sides whose best mates within the fractions above each score over this many times the median
    # side's best (a corner of one misread, which moves a chord or a depth) are scored together when within
    # the wider fractions below, and kept when they fit within wide_fit times that median.  0: never.
    poor_best_ratio: float = 1.5
    wide_length_difference: float = 0.3
    wide_depth_difference: float = 0.2
    wide_fit: float = 12.0             # ... within this many times that median: a misread side's true mate, not chance

    def __post_init__(self) -> None:
        check_numbers(self)

    @property
    def wide(self) -> "PrefilterConfig":
        """The pre-filters for poor sides (``poor_best_ratio``): the wider fractions, or these where narrower."""
        return replace(self, max_length_difference=max(self.max_length_difference, self.wide_length_difference),
                       max_depth_difference=max(self.max_depth_difference, self.wide_depth_difference))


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


def side_chords(points: np.ndarray) -> np.ndarray:
    """The distance between each side's two corners (its first and last sample), px, of sides (K, n, 2)."""
    return np.linalg.norm(points[:, -1] - points[:, 0], axis=1)


def length_compatible(chord_a: np.ndarray, chord_b: np.ndarray, arc_a: np.ndarray, arc_b: np.ndarray,
                      depth_a: np.ndarray, depth_b: np.ndarray, cfg: PrefilterConfig = PrefilterConfig()) -> np.ndarray:
    """Whether sides a and b (arrays that broadcast) pass the length and depth pre-filters.

    Parameters
    ----------
    chord_a, chord_b : ndarray
        The sides' chords (:func:`side_chords`), px.
    arc_a, arc_b : ndarray
        Their arclengths, px: the depths are compared relative to their mean.
    depth_a, depth_b : ndarray
        Their depths (:func:`side_descriptors`), px.
    cfg : PrefilterConfig

    Returns
    -------
    ndarray of bool
    """
    ok = np.abs(chord_a - chord_b) <= cfg.max_length_difference * 0.5 * (chord_a + chord_b)
    return ok & (np.abs(depth_a - depth_b) <= cfg.max_depth_difference * 0.5 * (arc_a + arc_b))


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
        Chords and depths within the pre-filters' fractions (:func:`length_compatible`).
    """
    a, b = np.asarray(tabs)[:, None], np.asarray(blanks)[None, :]
    return length_compatible(table.chord[a], table.chord[b], table.arclength[a], table.arclength[b],
                             table.depth[a], table.depth[b], cfg)
