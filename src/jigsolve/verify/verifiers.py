"""The oracle verifier, from the ground truth, for testing the loop (the robot's is jigsolve.robot.verifier)."""

from __future__ import annotations

import numpy as np

from ..model import Solution
from .protocol import Mating, Verdict


class OracleVerifier:
    """Answers from the ground truth: correct when the two pieces are neighbours there and the solution
    puts one where the truth puts it relative to the other (turn within ``max_turn_deg``, shift within
    ``max_shift`` of a piece's size).  For testing and measuring the feedback loop itself: it reads the
    truth, so it is no sensing verifier."""

    def __init__(self, truth: Solution, to_truth: dict[int, int], max_turn_deg: float = 10.0,
                 max_shift: float = 0.2):
        self.to_truth = to_truth
        self.cell, self.pose = {}, {}
        for k, pz in enumerate(truth.puzzles):
            for pl in pz.placements:
                self.cell[pl.piece] = (k, pl.row, pl.col)
                self.pose[pl.piece] = pl.transform
        self.centre = {p.id: np.asarray(p.outline, float).mean(axis=0) for p in truth.pieces if p.outline is not None}
        sizes = [np.ptp(np.asarray(p.outline, float), axis=0).mean() for p in truth.pieces if p.outline is not None]
        self.size = float(np.median(sizes)) if sizes else 1.0
        self.max_turn, self.max_shift = np.deg2rad(max_turn_deg), max_shift
        self.calls = 0

    @staticmethod
    def _relative(ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
        """inv(tb) o ta: piece a's scan pixels into piece b's scan pixels."""
        A = np.vstack([ta, [0, 0, 1]])
        B = np.vstack([tb, [0, 0, 1]])
        return (np.linalg.inv(B) @ A)[:2]

    def verify(self, mating: Mating) -> Verdict:
        """Judge the mating by the ground truth: both pieces neighbours there, turned and shifted alike.

        Parameters
        ----------
        mating : Mating
            The two sides and the poses the global solution gives them.

        Returns
        -------
        Verdict
            CORRECT, INCORRECT or UNDECIDABLE.
        """
        self.calls += 1
        a, b = self.to_truth.get(mating.fixed), self.to_truth.get(mating.moving)
        if a is None or b is None or a not in self.cell or b not in self.cell:
            return Verdict.UNDECIDABLE
        (ka, ra, ca), (kb, rb, cb) = self.cell[a], self.cell[b]
        if ka != kb or abs(ra - rb) + abs(ca - cb) != 1:
            return Verdict.INCORRECT
        sol = self._relative(mating.fixed_pose, mating.moving_pose)
        tru = self._relative(self.pose[a], self.pose[b])
        turn = np.arctan2(sol[1, 0], sol[0, 0]) - np.arctan2(tru[1, 0], tru[0, 0])
        turn = abs((turn + np.pi) % (2 * np.pi) - np.pi)
        # where each puts piece a's centre, in b's scan pixels
        c = np.append(self.centre.get(a, np.zeros(2)), 1.0)
        shift = float(np.linalg.norm(sol @ c - tru @ c))
        ok = turn < self.max_turn and shift < self.max_shift * self.size
        return Verdict.CORRECT if ok else Verdict.INCORRECT


class AskVerifier:
    """A person judges each mating: an image of the two pieces as the solution mates them is written into
    ``folder`` and ``ask`` (``input`` by default) puts the question; y (yes), n (no), anything else
    undecidable."""

    def __init__(self, outlines: dict[int, np.ndarray], folder, ask=input):
        self.outlines, self.folder, self.ask = outlines, folder, ask
        self.calls = 0

    def verify(self, mating: Mating) -> Verdict:
        """Draw the mating, ask, and answer as the person did.

        Parameters
        ----------
        mating : Mating

        Returns
        -------
        Verdict
            CORRECT for y or yes, INCORRECT for n or no, UNDECIDABLE otherwise.
        """
        from pathlib import Path

        from ..files import write_image

        self.calls += 1
        if mating.fixed not in self.outlines or mating.moving not in self.outlines:
            return Verdict.UNDECIDABLE
        path = Path(self.folder) / f"mating_{self.calls:04d}_{mating.fixed}_{mating.moving}.png"
        write_image(path, draw_mating(self.outlines[mating.fixed], self.outlines[mating.moving],
                                      mating.fixed_pose, mating.moving_pose))
        answer = str(self.ask(f"do pieces {mating.fixed} (blue) and {mating.moving} (orange) mate as shown in "
                              f"{path}? [y/n, anything else: cannot tell] ")).strip().lower()
        if answer in ("y", "yes"):
            return Verdict.CORRECT
        return Verdict.INCORRECT if answer in ("n", "no") else Verdict.UNDECIDABLE


def draw_mating(fixed: np.ndarray, moving: np.ndarray, fixed_pose: np.ndarray, moving_pose: np.ndarray,
                size: int = 480) -> np.ndarray:
    """Two piece outlines (scan px) posed as the solution mates them, filled, on white.

    Parameters
    ----------
    fixed, moving : ndarray (n, 2)
        The outlines, each in its scan's pixels.
    fixed_pose, moving_pose : ndarray (2, 3)
        Scan pixels -> the assembled picture.
    size : int
        The image's longer side, px.

    Returns
    -------
    ndarray (h, w, 3) uint8
        RGB: the fixed piece blue, the moving one orange.
    """
    import cv2

    posed = [np.asarray(o, float) @ np.asarray(t)[:, :2].T + np.asarray(t)[:, 2]
             for o, t in ((fixed, fixed_pose), (moving, moving_pose))]
    lo = np.min([p.min(axis=0) for p in posed], axis=0)
    hi = np.max([p.max(axis=0) for p in posed], axis=0)
    scale = (size - 40) / max(float((hi - lo).max()), 1e-9)
    w, h = (np.ceil((hi - lo) * scale) + 40).astype(int)
    img = np.full((h, w, 3), 255, np.uint8)
    for pts, colour in zip(posed, ((70, 130, 230), (240, 150, 40))):
        poly = np.round(((pts - lo) * scale + 20) * 16).astype(np.int32)
        cv2.fillPoly(img, [poly], colour, cv2.LINE_AA, shift=4)
        cv2.polylines(img, [poly], True, (0, 0, 0), 1, cv2.LINE_AA, shift=4)
    return img


def oracle_from_truth(pieces: list, truth: Solution, truth_dir=None, min_share: float = 0.5) -> OracleVerifier:
    """The oracle for the pieces found in scans, from the ground truth of those scans.

    Parameters
    ----------
    pieces : list of Piece
        The pieces vision found.
    truth : Solution
        The ground truth (``jigsolve generate``'s ground_truth.json).
    truth_dir : Path, optional
        What the truth's relative sources are resolved against.
    min_share : float
        At least this share of the pieces must be found in the truth.

    Returns
    -------
    OracleVerifier

    Raises
    ------
    ValueError
        The truth holds too few of the pieces: the truth of other scans.
    """
    from ..score import match_pieces

    to_truth = match_pieces(Solution((), tuple(pieces)), truth, truth_dir=truth_dir)
    if len(to_truth) < min_share * len(pieces):
        raise ValueError(f"the truth holds {len(to_truth)} of the {len(pieces)} pieces found in the scans: it is "
                         "the truth of other scans")
    return OracleVerifier(truth, to_truth)
