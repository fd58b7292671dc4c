"""Vision results against ground truth: pieces found, corner error, side classes.

Used by the tests and by ``benchmarks/vision.py`` on synthetic sets.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .model import Solution
from .score import match_pieces

__all__ = ["VisionAccuracy", "vision_accuracy"]


@dataclass(frozen=True)
class VisionAccuracy:
    """The vision stage against the truth: pieces found, corner errors (fractions of a side), side classes right."""

    truth_pieces: int
    found: int                   # vision pieces matched to a truth piece
    corner_errors: np.ndarray    # per matched corner: distance / mean side length of the true piece
    classes_right: int           # matched pieces whose four side classes are all right
    sides_right: int             # matched sides classed right

    @property
    def corners_within(self) -> float:
        """Fraction of corners within 1.5 % of the side length (the vision issue's measure)."""
        return float((self.corner_errors < 0.015).mean()) if len(self.corner_errors) else 0.0

    def as_dict(self) -> dict:
        """The measures as plain numbers for a benchmark's JSON line.

        Returns
        -------
        dict
            Pieces found, the fraction of corners within 1.5 % of the side length,
            the median, 99.5th percentile and largest corner error (percent of the
            side length), and the pieces and sides whose classes are right.
        """
        e = self.corner_errors
        return {
            "truth_pieces": self.truth_pieces,
            "found": self.found,
            "corners_within_1.5pct": round(self.corners_within, 5),
            "corner_error_median_pct": round(float(np.median(e)) * 100, 4) if len(e) else None,
            "corner_error_p99.5_pct": round(float(np.percentile(e, 99.5)) * 100, 4) if len(e) else None,
            "corner_error_max_pct": round(float(e.max()) * 100, 4) if len(e) else None,
            "pieces_with_all_classes_right": self.classes_right,
            "side_classes_right": round(self.sides_right / (4 * self.found), 5) if self.found else None,
        }


def vision_accuracy(found: Solution, truth: Solution, found_dir: Path | None = None,
                    truth_dir: Path | None = None) -> VisionAccuracy:
    """Compare the pieces of ``found`` with those of ``truth``.

    Pieces are matched by source and centroid (as in scoring); each found
    piece's corners are compared with the true ones under the cyclic shift
    that fits best, and its side classes under the same shift.

    Parameters
    ----------
    found : Solution
        The vision stage's pieces (``placements`` are not needed).
    truth : Solution
        The generator's ground truth.
    found_dir, truth_dir : Path, optional
        The folders the two were read from, so that relative ``source`` paths
        compare equal.

    Returns
    -------
    VisionAccuracy
    """
    match = match_pieces(found, truth, found_dir, truth_dir)
    tp = truth.piece_by_id()
    errors, classes, sides = [], 0, 0
    for fp in found.pieces:
        if fp.id not in match:
            continue
        t = tp[match[fp.id]]
        side = float(np.linalg.norm(np.diff(t.corners, axis=0, append=t.corners[:1]), axis=1).mean())
        shifts = [np.linalg.norm(fp.corners - np.roll(t.corners, -k, axis=0), axis=1) for k in range(4)]
        k = int(np.argmin([d.sum() for d in shifts]))
        errors += list(shifts[k] / side)
        right = [fp.sides[i].kind == t.sides[(i + k) % 4].kind for i in range(4)]
        sides += sum(right)
        classes += all(right)
    return VisionAccuracy(len(truth.pieces), len(match), np.array(errors), classes, sides)
