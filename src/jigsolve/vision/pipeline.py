"""From scans to pieces with four classified sides (Burdea & Wolfson, II-B 1-6).

:func:`extract_pieces` runs the steps of this package over a list of images:
segment each scan, take every blob's sub-pixel boundary, judge blobs against
the typical piece size over all inputs, smooth, find the breakpoints, split
and classify the sides.  Every blob ends up either as a piece or in
``rejected`` with its reason; unreadable inputs are reported, not fatal.
"""

from __future__ import annotations

from collections import Counter

from concurrent.futures import as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterable

import cv2
import numpy as np
from scipy.ndimage import find_objects
from scipy.spatial import cKDTree

from ..parallel import dask_client, process_pool
from ..model import Piece, Side, Solution
from .colour import boundary_reading, side_colours
from .contour import piece_boundary, resample_closed, signed_area
from .image import DEFAULT_MAX_PIXELS, decode_image, fit_within, image_digest, read_bytes, read_image
from .corners import CornerConfig, find_breakpoints, ranked_breakpoints
from .cut_edge import CutEdgeConfig, grown_to_rims, with_cut_edges
from .segment import SegmentConfig, contrast, is_scanner_lid, segment
from .shadow import ShadowConfig, scan_shadow, without_shadow
from .twosided import TwinConfig, set_aside_backs
from .sides import SideConfig, classify_side, resample_side, side_arclength, split_sides
from .smooth import gaussian_smooth, polyline_length, shortest_path_in_strip

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
SMOOTHINGS = ("strip", "gaussian", "none")


@dataclass(frozen=True)
class VisionConfig:
    """All parameters of the vision stage (Burdea & Wolfson, II-B 1-6).

    A user sets ``back``, ``smoothing``, ``sides.samples``, ``scale_tolerance`` and ``max_pixels``; the rest
    are tuned on the synthetic and real sets (docs/benchmarks.md, "Vision").

    Attributes
    ----------
    smoothing : {'none', 'strip', 'gaussian'}
        'strip' is the paper's shortest path in the 2-epsilon strip; none is measured best.
    epsilon : float
        The strip's half-width, px.
    min_area_ratio, max_area_ratio : float
        Blobs smaller or larger than these times the typical blob are rejected.
    scale_tolerance : float
        A photo whose median piece is more than this fraction off the median over all photos (holding at
        least ``scale_min_pieces``) is brought to the common scale; 0: never.
    max_pixels : int
        Larger images are refused by name before they are decoded.
    max_piece_ratio : float
        A piece enclosing more than this times the median piece's area is two pieces touching or overlapping.
    own_size : float
        An input whose blobs' median area is over this many times the median over all inputs, or under its
        inverse (with at least ``scale_min_pieces`` blobs), has its blobs judged against its own median:
        pieces of another puzzle, or scanned at another resolution.
    min_contrast : float
        An image whose pieces stand from the board by less than this many times the board's own variation
        (:func:`jigsolve.vision.segment.contrast`) is named in a warning with both numbers.
    twins : TwinConfig
        Scans of both sides of the same pieces (:mod:`jigsolve.vision.twosided`): the backs are set aside.
    shadow : ShadowConfig
        A photo's drop shadow (:mod:`jigsolve.vision.shadow`), taken off every outline.
    cut_edge : CutEdgeConfig
        The pieces' cut edges on a pale board (:mod:`jigsolve.vision.cut_edge`), a second cue beside colour.
    """

    segment: SegmentConfig = field(default_factory=SegmentConfig)
    corners: CornerConfig = field(default_factory=CornerConfig)
    sides: SideConfig = field(default_factory=SideConfig)
    smoothing: str = "none"
    epsilon: float = 0.7
    gaussian_sigma: float = 1.5       # for smoothing="gaussian", in samples
    max_boundary_samples: int = 2500  # boundary resampled at 1 px, or coarser for huge pieces
    min_area_ratio: float = 0.4
    max_area_ratio: float = 2.2
    back: bool = False                # scans of piece backs (mirror images)
    colour_offsets_px: tuple[float, ...] = (4.0, 8.0)   # depths inside the boundary where the picture along
                                                          # each side is read (vision.colour), px
    strip_depths_px: tuple[float, ...] = (4.0, 8.0, 16.0)  # depths of the strip along each side whose
    #                                   gradients continue across a mating (match.picture), px; () none
    scale_tolerance: float = 0.06     # the real photo sets spread 2 %, pokemon-pink's 14 %
    scale_min_pieces: int = 5
    max_pixels: int = DEFAULT_MAX_PIXELS
    max_piece_ratio: float = 1.7      # single real pieces reach 1.57 times the median
    own_size: float = 1.5             # the real sets' inputs lie within 0.75 to 1.21 of their set's median
    min_contrast: float = 3.0         # pieces standing less than this many times the board's own variation
    #                                   from it cannot be found: the image is named with both numbers
    twins: TwinConfig = field(default_factory=TwinConfig)
    shadow: ShadowConfig = field(default_factory=ShadowConfig)
    cut_edge: CutEdgeConfig = field(default_factory=CutEdgeConfig)
    border_tolerance: float = 0.15    # a blob on the image border is a whole frame piece when its contact with
    #                                   the border is a frame side's length within this fraction (border_piece)

    def __post_init__(self) -> None:
        if not 0 <= self.scale_tolerance <= 1:   # NaN too
            raise ValueError(f"scale_tolerance must be 0 to 1, got {self.scale_tolerance}")
        if not self.max_pixels >= 1:
            raise ValueError(f"max_pixels must be at least 1, got {self.max_pixels}")
        if self.smoothing not in SMOOTHINGS:
            raise ValueError(f"smoothing must be one of {SMOOTHINGS}, got {self.smoothing!r}")


@dataclass(frozen=True, eq=False)
class Blob:
    """A connected foreground region of one scan and its boundary in source pixels."""

    source: str
    image_index: int
    area: float
    boundary: np.ndarray | None
    touches_border: bool
    colours: np.ndarray | None = None   # Lab colour just inside each boundary point (vision.colour)
    strip: np.ndarray | None = None     # (m, depths, 3) Lab colours at each of VisionConfig.strip_depths_px
    border_runs: dict = field(default_factory=dict)   # image side ('top', ...) -> longest contact with it, px
    made: tuple | None = None   # (Piece, None) or (None, reason): piece_from_blob done in the scan's worker
    shadow: tuple = (0.0, 0.0)  # the scan's drop shadow taken off the boundary (vision.shadow), px
    cut_edge: bool = False      # made or changed by the pieces' cut edges (vision.cut_edge)

    @property
    def centroid(self) -> tuple[float, float]:
        b = self.boundary
        x, y = b[:, 0], b[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        a = 0.5 * cross.sum()
        return (float(((x + np.roll(x, -1)) * cross).sum() / (6 * a)),
                float(((y + np.roll(y, -1)) * cross).sum() / (6 * a)))


@dataclass(eq=False)
class VisionResult:
    """What the vision stage found: pieces and rejected blobs, the blobs, unreadable inputs, warnings, images
    read."""

    solution: Solution                 # pieces and rejected, no puzzles
    blobs: list[Blob]
    errors: list[str]                  # unreadable inputs, one line each
    warnings: list[str]                # e.g. an image with no pieces
    sources: list[str]                 # the images read, in order


# Files in a folder of scans that show no loose pieces: a photo of the assembled puzzle, another solver's
# output, the box (the naming of ../shared/data and of the repositories it comes from).
NOT_LOOSE_PIECES = (("assembled", "a photo of the assembled puzzle"), ("solver_output", "another solver's output"),
                    ("box", "a photo of the box"))


def not_loose_pieces(path: str | Path) -> str | None:
    """Why an image found in a folder is no scan of loose pieces, judged by its name; None when it may be one.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str or None
    """
    stem = Path(path).stem.lower()
    for prefix, what in NOT_LOOSE_PIECES:
        if stem == prefix or stem.startswith(prefix + "_") or stem.startswith(prefix + "-"):
            return what
    return None


def skipped_in_folders(inputs: Iterable[str]) -> list[str]:
    """One line per image that :func:`collect_inputs` leaves out of a folder, with the reason.

    Parameters
    ----------
    inputs : iterable of str
        As given to :func:`collect_inputs`.

    Returns
    -------
    list of str
    """
    lines = []
    for raw in inputs:
        try:
            images = _folder_images(Path(raw)) if Path(raw).is_dir() else []
        except OSError:
            continue
        lines += [f"{q}: left out, its name says it is {why} (give it by name to use it)"
                  for q in images if (why := not_loose_pieces(q))]
    return lines


def _folder_images(folder: Path) -> list[Path]:
    """The image files of a folder by suffix, sorted (loose pieces or not)."""
    return sorted(q for q in folder.iterdir() if q.is_file() and q.suffix.lower() in IMAGE_SUFFIXES)


def collect_inputs(inputs: Iterable[str]) -> tuple[list[str], list[str]]:
    """Image paths from files and folders (folders: their images, sorted; other files skipped).

    A folder's images named as a photo of the assembled puzzle (``assembled.*``), another solver's output
    (``solver_output_*``) or the box (``box.*``) are left out (:func:`skipped_in_folders` says which).

    Parameters
    ----------
    inputs : iterable of str
        Image files and folders, as the user gave them.

    Returns
    -------
    (paths, errors) : (list of str, list of str)
        The paths as the user gave them (joined with the folder), and one error line per input that does not
        exist or cannot be listed.
    """
    paths, errors = [], []
    for raw in inputs:
        p = Path(raw)
        try:
            if p.is_dir():
                found = [q for q in _folder_images(p) if not not_loose_pieces(q)]
                if not found:
                    errors.append(f"{raw}: folder holds no images ({', '.join(IMAGE_SUFFIXES)})")
                paths += [str(q) for q in found]
            elif p.is_file():
                paths.append(str(p))
            else:
                errors.append(f"{raw}: no such file or folder")
        except OSError as e:
            errors.append(f"{raw}: cannot be read ({e.strerror or e})")
    return paths, errors


def image_blobs(rgb: np.ndarray, source: str, image_index: int, cfg: VisionConfig) -> tuple[list[Blob], int]:
    """Blobs of one scan with their sub-pixel boundaries; also the number of dust specks removed.

    Parameters
    ----------
    rgb : ndarray (h, w, 3) uint8
        The scan.
    source : str
        Its path, recorded in each blob.
    image_index : int
        Its place among the inputs.
    cfg : VisionConfig

    Returns
    -------
    (blobs, specks) : (list of Blob, int)
    """
    seg = grown_to_rims(with_cut_edges(segment(rgb, cfg.segment), cfg.cut_edge), cfg.cut_edge)
    return blobs_of(seg, rgb, source, image_index, cfg), seg.specks


def blobs_of(seg, rgb: np.ndarray, source: str, image_index: int, cfg: VisionConfig) -> list[Blob]:
    """The blobs of a segmented scan with their sub-pixel boundaries and colours (:func:`image_blobs`).

    Parameters
    ----------
    seg : Segmentation
        The scan's segmentation.
    rgb : ndarray (h, w, 3) uint8
        The scan.
    source : str
        Its path, recorded in each blob.
    image_index : int
        Its place among the inputs.
    cfg : VisionConfig

    Returns
    -------
    list of Blob
    """
    h, w = seg.labels.shape
    n = int(seg.labels.max())
    objects = find_objects(seg.labels)
    blobs = []
    pad = 6
    lid = is_scanner_lid(seg.background)
    shadow = scan_shadow(seg, cfg.shadow)
    for lab in range(1, n + 1):
        sl = objects[lab - 1]
        if sl is None:
            continue
        y0, y1, x0, x1 = sl[0].start, sl[0].stop, sl[1].start, sl[1].stop
        touches = y0 == 0 or x0 == 0 or y1 == h or x1 == w
        Y0, Y1, X0, X1 = max(0, y0 - pad), min(h, y1 + pad), max(0, x0 - pad), min(w, x1 + pad)
        mask = seg.labels[Y0:Y1, X0:X1] == lab
        area = float(mask.sum())
        mended = seg.mended is not None and bool(seg.mended[lab])   # by the cut edges: its print may be pale
        boundary = None
        if not touches:
            # on a lid, the edge of pale print lies halfway to the print just inside; a mended blob's extent
            # is its cut edge's, so pale print in it is no shadow
            try:
                boundary = piece_boundary(seg.distance[Y0:Y1, X0:X1], mask, seg.lab[Y0:Y1, X0:X1],
                                          on_lid=lid and not mended, local=3.0 if mended or lid else 0.0) + (X0, Y0)
            except ValueError:
                boundary = None
        if boundary is None:
            cs, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            boundary = max(cs, key=len)[:, 0, :].astype(float) + (X0, Y0)
        boundary = without_shadow(boundary, shadow)
        colours, strip = boundary_reading(rgb, boundary, cfg.colour_offsets_px, cfg.strip_depths_px)
        runs = border_runs(seg.labels, lab, (y0, y1, x0, x1)) if touches else {}
        blobs.append(Blob(source, image_index, area, boundary, touches, colours, strip, runs, shadow=shadow,
                          cut_edge=mended))
    return blobs


def border_runs(labels: np.ndarray, lab: int, box: tuple[int, int, int, int]) -> dict:
    """The longest run of label ``lab`` along each image side its bounding ``box`` (y0, y1, x0, x1) reaches, px."""
    h, w = labels.shape
    y0, y1, x0, x1 = box
    lines = {"top": (y0 == 0, lambda: labels[0, x0:x1]), "bottom": (y1 == h, lambda: labels[h - 1, x0:x1]),
             "left": (x0 == 0, lambda: labels[y0:y1, 0]), "right": (x1 == w, lambda: labels[y0:y1, w - 1])}
    return {side: _longest_run(line() == lab) for side, (reached, line) in lines.items() if reached}


def _longest_run(line: np.ndarray) -> float:
    """The longest run of True in a 1-D boolean array."""
    edges = np.diff(np.r_[0, line.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return float((ends - starts).max()) if len(starts) else 0.0


def smooth_boundary(points: np.ndarray, cfg: VisionConfig) -> np.ndarray:
    """The boundary smoothed as ``cfg.smoothing`` says: the paper's 2-epsilon strip, a Gaussian, or not at all."""
    if cfg.smoothing == "strip":
        return shortest_path_in_strip(points, cfg.epsilon)
    if cfg.smoothing == "gaussian":
        return gaussian_smooth(points, cfg.gaussian_sigma)
    return points


def piece_from_blob(blob: Blob, pid: int, cfg: VisionConfig) -> Piece:
    """A piece from a blob: boundary, breakpoints, four sides classed and sampled (II-B 3-6).

    Parameters
    ----------
    blob : Blob
    pid : int
        The piece's id.
    cfg : VisionConfig

    Returns
    -------
    Piece

    Raises
    ------
    ValueError
        With the reason the blob is no piece (no rectangle of corners, four straight sides...).
    """
    raw = blob.boundary
    perimeter = polyline_length(raw)
    spacing = max(1.0, perimeter / cfg.max_boundary_samples)
    b = resample_closed(raw, spacing)
    if signed_area(b) > 0:
        b = b[::-1]
    # Breakpoints come from the unsmoothed boundary: its line fits beat every smoothing
    # in the benchmark (smoothing rounds the corners).  The sides, for matching, come
    # from the smoothed boundary, whose samples correspond one to one.
    bp = find_breakpoints(b, cfg.corners)
    s = smooth_boundary(b, cfg)
    centroid = np.array(blob.centroid)
    colour_of = strip_of = None
    if blob.colours is not None:
        def colour_of(samples):
            return side_colours(blob.boundary, blob.colours, samples)
    if blob.strip is not None:
        def strip_of(samples):
            return side_colours(blob.boundary, blob.strip, samples)
    sides = sides_at_breakpoints(s, bp, cfg.sides, centroid, colour_of, strip_of)
    return Piece(id=pid, source=blob.source, centroid=tuple(centroid), corners=bp.points, sides=sides,
                 outline=s[:: max(1, int(round(2.0 / spacing)))], back=cfg.back)


def sides_at_breakpoints(boundary: np.ndarray, bp, side_cfg: SideConfig, centroid: np.ndarray,
                         colour_of=None, strip_of=None) -> tuple[Side, ...]:
    """The four sides of a closed ``boundary`` split at breakpoints ``bp``: classed, sampled at equal
    arclength relative to ``centroid``; ``colour_of(samples)`` gives their colour profiles and
    ``strip_of(samples)`` their colour strips (None: none).

    ValueError with the reason when they make no piece of a rectangular puzzle.
    """
    sides_pts = split_sides(boundary, bp.index)
    # a rounded corner's arc is no part of the straight sides it joins: classed without it
    kinds = [classify_side(_trimmed(sp, bp.rounding[k], bp.rounding[(k + 1) % 4]), bp.points, side_cfg)
             for k, sp in enumerate(sides_pts)]
    # three straight sides end a strip (a 1 x N puzzle), two opposite ones are its middle; four are no piece
    if kinds.count("flat") > 3:
        raise ValueError("four straight sides: not a piece of a jigsaw puzzle")
    samples = [resample_side(sp, side_cfg) for sp in sides_pts]
    colours = colour_of(samples) if colour_of is not None else [None] * len(samples)
    strips = strip_of(samples) if strip_of is not None else [None] * len(samples)
    return tuple(Side(kind, points=pts - centroid, arclength=side_arclength(sp), colours=col, strip=st)
                 for sp, pts, kind, col, st in zip(sides_pts, samples, kinds, colours, strips))


def _trimmed(side: np.ndarray, start: float, end: float) -> np.ndarray:
    """The side less ``start`` px of arclength at its start and ``end`` px at its end (kept whole when short)."""
    if not (start or end):
        return side
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(side, axis=0), axis=1))]
    keep = (s >= start) & (s <= s[-1] - end)
    return side[keep] if keep.sum() >= 8 else side


def other_breakpoints(piece: Piece, cfg: VisionConfig = VisionConfig(), top: int = 8,
                      colours: bool = True) -> list[Piece]:
    """The piece rebuilt on the next-best choices of its four breakpoints (:func:`ranked_breakpoints`).

    From its stored (smoothed) outline: each choice splits it into four
    sides, classed and sampled as :func:`piece_from_blob` does; with
    ``colours``, the side colours are carried over from the old sides
    (:func:`carried_colours`; without, a caller that keeps few of the choices
    carries them over for those alone).  Choices whose corners are the
    piece's own, or that make a piece no rectangular puzzle has, are left out.
    """
    if piece.outline is None:
        return []
    o = np.asarray(piece.outline, float)
    if signed_area(o) > 0:
        o = o[::-1]
    n_samples = len(piece.sides[0].points) if piece.sides[0].points is not None else cfg.sides.samples
    side_cfg = replace(cfg.sides, samples=n_samples)
    centroid = np.asarray(piece.centroid)
    k = piece.scale   # the sides are in the common scale, the outline in source px
    own = np.asarray(piece.corners, float)
    out = []
    try:
        choices = ranked_breakpoints(o, cfg.corners, top + 1)
    except ValueError:
        return []
    for bp in choices:
        if np.allclose(np.sort(bp.points, axis=0), np.sort(own, axis=0), atol=1.0):
            continue   # the piece's own corners
        try:
            sides = sides_at_breakpoints(o, bp, side_cfg, centroid)
        except ValueError:
            continue   # no piece of a rectangular puzzle
        alt = rescaled(replace(piece, corners=bp.points, sides=sides, scale=1.0), k)
        out.append(carried_colours(alt, piece) if colours else alt)
        if len(out) >= top:
            break
    return out


def carried_colours(new: Piece, old: Piece) -> Piece:
    """``new`` (the same piece on other breakpoints) with each side sample given the colour and colour strip
    of ``old``'s nearest side sample; as it is when ``old`` lacks them."""
    sides = [s for s in old.sides if s.points is not None and s.colours is not None]
    if len(sides) != 4 or any(s.points is None for s in new.sides):
        return new
    points = np.vstack([s.points for s in sides])
    near = cKDTree(points).query(np.vstack([s.points for s in new.sides]))[1]
    cut = np.cumsum([len(s.points) for s in new.sides])[:-1]
    colours = np.split(np.vstack([s.colours for s in sides])[near], cut)
    strips = (np.split(np.vstack([s.strip for s in sides])[near], cut) if all(s.strip is not None for s in sides)
              else [None] * 4)
    return replace(new, sides=tuple(replace(s, colours=c, strip=st) for s, c, st in zip(new.sides, colours, strips)))


def piece_size(piece: Piece) -> float:
    """Mean distance between a piece's consecutive breakpoints, source px: its size in its photo."""
    c = np.asarray(piece.corners, float)
    return float(np.linalg.norm(np.diff(c, axis=0, append=c[:1]), axis=1).mean())


def photo_scales(pieces: list[Piece], tolerance: float, min_pieces: int = 5) -> dict[str, float]:
    """Scale factors (common px per source px) for the photos whose pieces are another size than the rest.

    Each photo's size is the median :func:`piece_size` of its pieces (of its
    folder's, with fewer than ``min_pieces``: :func:`own_medians`), the
    common one the median over all pieces in its folder (another folder may
    hold another puzzle, of other pieces); a photo more than ``tolerance``
    (a fraction) off it gets the factor that brings it there.  Photos left
    out are not in the result (factor 1).
    """
    if tolerance <= 0 or not pieces:
        return {}
    sizes = [(p.source, piece_size(p)) for p in pieces]
    common = {f: float(np.median(vs)) for f, vs in _grouped(sizes, _folder).items()}
    out = {}
    for src, own in own_medians(sizes, min_pieces).items():
        ref = common[_folder(src)]
        if own > 0 and abs(own / ref - 1.0) > tolerance:
            out[src] = ref / own
    return out


def plausibility(pieces: list[Piece], min_body: float = 0.7, max_surplus: float = 0.05) -> tuple[dict, list[str]]:
    """Checks of the pieces against the whole set that show wrong corners before matching.

    A whole puzzle has as many tabs as blanks; a piece's four corners enclose most of its area
    (measured: 0.75 and more on the solved real sets, under 0.7 where corners fell on tab tips and
    blank mouths).

    Parameters
    ----------
    pieces : list of Piece
    min_body : float
        Corners enclosing less than this fraction of their piece's area are suspect.
    max_surplus : float
        More tabs than blanks (or the reverse) by this fraction of all of them is reported.

    Returns
    -------
    (stats, warnings) : (dict, list of str)
        ``tab_blank_surplus`` (tabs less blanks) and ``corners_suspect`` (piece ids); one line each
        when over the limits.
    """
    kinds = [s.kind for p in pieces for s in p.sides]
    surplus = kinds.count("tab") - kinds.count("blank")
    suspect = [p.id for p in pieces if p.outline is not None
               and _area(p.corners) < min_body * _area(p.outline)]
    warnings = []
    if abs(surplus) > max(4, max_surplus * (kinds.count("tab") + kinds.count("blank"))):
        more = "tabs than blanks" if surplus > 0 else "blanks than tabs"
        warnings.append(f"the sides found hold {abs(surplus)} more {more} (a whole puzzle has as many of each): "
                        "some corners or sides are probably wrong")
    if suspect:
        has = "piece has" if len(suspect) == 1 else "pieces have"
        warnings.append(f"{len(suspect)} {has} corners enclosing under {min_body:.0%} of their area, probably "
                        "wrong (on tab tips or blank mouths): " + ", ".join(map(str, suspect[:20]))
                        + (" ..." if len(suspect) > 20 else ""))
    return {"tab_blank_surplus": surplus, "corners_suspect": suspect}, warnings


def _area(points: np.ndarray) -> float:
    return abs(signed_area(np.asarray(points, float)))


def rescaled(piece: Piece, scale: float) -> Piece:
    """The piece with its sides (points, arclengths) in a common scale ``scale`` times its source pixels."""
    sides = tuple(replace(s, points=None if s.points is None else s.points * (scale / piece.scale),
                          arclength=None if s.arclength is None else s.arclength * (scale / piece.scale))
                  for s in piece.sides)
    return replace(piece, sides=sides, scale=scale)


def split_oversized(pieces: list[Piece], ratio: float, min_pieces: int = 5, own_size: float = 1.5
                    ) -> tuple[list[Piece], list[dict]]:
    """Pieces whose outline encloses more than ``ratio`` times the median piece's area (an input far off has
    its own, :func:`typical_by_source`), set apart.

    Such a blob is two pieces touching or lying on each other, whose outline can still show four corners.
    Returns the other pieces, numbered anew in order, and one ``rejected`` entry per piece set apart.
    """
    if len(pieces) < min_pieces or ratio <= 0:
        return pieces, []
    areas = np.array([abs(signed_area(np.asarray(p.outline, float))) for p in pieces])
    common, own = typical_by_source([(p.source, float(a)) for p, a in zip(pieces, areas)], own_size, min_pieces)
    rel = areas / np.maximum([own.get(p.source, common) for p in pieces], 1e-9)
    keep = [p for p, r in zip(pieces, rel) if r <= ratio]
    if len(keep) == len(pieces):
        return pieces, []
    out = [{"source": p.source, "centroid": [round(p.centroid[0], 2), round(p.centroid[1], 2)],
            "reason": f"too large for one piece ({r:.2f} times the median piece's area): two pieces touching or "
            "overlapping?", "area": round(float(a), 1)} for p, r, a in zip(pieces, rel, areas) if r > ratio]
    return [replace(p, id=k) for k, p in enumerate(keep)], out


def _scan_blobs(src: str, index: int, cfg: VisionConfig,
                data: bytes | None = None) -> tuple[list[Blob], int, str | None, str | None, tuple]:
    """Blobs of one input image, dust specks removed, the error line when it is unreadable, the pixels' digest,
    the contrast of its pieces against the board (:func:`jigsolve.vision.segment.contrast`).

    Each whole blob's piece is made here too (:func:`piece_from_blob`, in ``Blob.made``), so that it is made
    in the scan's worker; whether the blob is a piece's size is judged later, against every scan's blobs.
    ``data``: the file's bytes, read by the caller (a cluster's workers need not see the files).
    """
    try:
        rgb = decode_image(data, src, cfg.max_pixels) if data is not None else read_image(src, cfg.max_pixels)
    except ValueError as e:
        return _unreadable(e)
    seg = grown_to_rims(with_cut_edges(segment(rgb, cfg.segment), cfg.cut_edge), cfg.cut_edge)
    blobs = [b if b.touches_border else replace(b, made=_make(b, cfg)) for b in blobs_of(seg, rgb, src, index, cfg)]
    return blobs, seg.specks, None, image_digest(rgb), contrast(seg)


def _unreadable(e: ValueError) -> tuple:
    """:func:`_scan_blobs`'s answer for an input that cannot be read: no blobs, its error line."""
    return [], 0, str(e), None, (0.0, 0.0)


def _make(blob: Blob, cfg: VisionConfig) -> tuple:
    try:
        return piece_from_blob(blob, 0, cfg), None
    except ValueError as e:
        return None, str(e)


def _made_piece(blob: Blob, pid: int, cfg: VisionConfig) -> Piece:
    """The blob's piece with id ``pid``: the one its scan's worker made, else made now; ValueError as
    :func:`piece_from_blob`."""
    if blob.made is None:
        return piece_from_blob(blob, pid, cfg)
    piece, reason = blob.made
    if piece is None:
        raise ValueError(reason)
    return replace(piece, id=pid)


def _on_dask(sources: list[str], cfg: VisionConfig, client, progress) -> list:
    """:func:`_scan_blobs` of each scan on a dask.distributed cluster, the files' bytes sent from here."""
    from distributed import as_completed as dask_completed

    per_image: list = [None] * len(sources)
    futures = {}
    for i, src in enumerate(sources):
        try:
            data = read_bytes(src)
        except ValueError as e:
            per_image[i] = _unreadable(e)
            continue
        futures[client.submit(_scan_blobs, src, i, cfg, data, pure=False)] = i
    done = len(sources) - len(futures)
    for fut in dask_completed(list(futures)):
        per_image[futures[fut]] = fut.result()
        done += 1
        if progress:
            progress("segmenting", done, len(sources))
    return per_image


def segment_scans(sources: list[str], cfg: VisionConfig, progress=None, workers: int = 1,
                  dask_address=None) -> list:
    """Each scan's blobs, dust specks, error line and pixel digest (:func:`_scan_blobs`), in input order;
    on a dask.distributed cluster when ``dask_address`` (an address or a ``distributed.Client``) is given."""
    if dask_address is not None:
        with dask_client(dask_address, "the vision stage on a dask cluster") as client:
            return _on_dask(sources, cfg, client, progress)
    per_image: list = [None] * len(sources)
    if workers > 1 and len(sources) > 1:
        with process_pool(workers) as pool:
            futures = {pool.submit(_scan_blobs, src, i, cfg): i for i, src in enumerate(sources)}
            for done, fut in enumerate(as_completed(futures), 1):
                per_image[futures[fut]] = fut.result()
                if progress:
                    progress("segmenting", done, len(sources))
    else:
        for i, src in enumerate(sources):
            per_image[i] = _scan_blobs(src, i, cfg)
            if progress:
                progress("segmenting", i + 1, len(sources))
    return per_image


def _blob_reason(blob: Blob, typical: float, cfg: VisionConfig) -> str | None:
    """Why a blob's area is no piece's (too small, too large), or None."""
    if blob.area < cfg.min_area_ratio * typical:
        return f"too small for a piece ({blob.area / typical:.2f} of the typical piece area)"
    if blob.area > cfg.max_area_ratio * typical:
        return f"too large for a piece ({blob.area / typical:.2f} times the typical piece area)"
    return None


def typical_by_source(values: list[tuple[str, float]], far: float, min_count: int) -> tuple[float, dict[str, float]]:
    """The median of ``values`` (source, value) over all sources, and each source's own median where it is
    over ``far`` times that median or under its inverse and the source has at least ``min_count`` values.

    Parameters
    ----------
    values : list of (str, float)
        Each blob's or piece's source and its area, px^2.
    far : float
        How far off (a ratio, over 1) a source's median must be to count on its own.
    min_count : int
        Values a source needs for a median of its own.

    Returns
    -------
    (float, dict)
        The median of all (0 without values), and source -> its own median for those far off.
    """
    if not values:
        return 0.0, {}
    common = float(np.median([v for _, v in values]))
    own = own_medians(values, min_count)
    return common, {src: m for src, m in own.items() if common > 0 and not 1 / far <= m / common <= far}


def _folder(src: str) -> str:
    return str(Path(src).parent)


def _grouped(values: list[tuple[str, float]], key: Callable[[str], str]) -> dict[str, list[float]]:
    """The values (source, value) grouped by ``key`` of their source."""
    out: dict[str, list[float]] = {}
    for src, v in values:
        out.setdefault(key(src), []).append(v)
    return out


def own_medians(values: list[tuple[str, float]], min_count: int) -> dict[str, float]:
    """Each source's median of ``values`` (source, value): its own with at least ``min_count`` values, else
    its folder's (scans of one puzzle share a folder and a resolution), else none."""
    folders = _grouped(values, _folder)
    out = {}
    for src, vs in _grouped(values, str).items():
        of_folder = folders[_folder(src)]
        if len(vs) >= min_count or len(of_folder) >= min_count:
            out[src] = float(np.median(vs if len(vs) >= min_count else of_folder))
    return out


def pieces_from_blobs(blobs: list[Blob], cfg: VisionConfig, progress=None) -> tuple[list[Piece], list[dict], float]:
    """The pieces among the blobs (breakpoints and sides, II-B 4-6) and the rest with their reasons;
    also the typical blob area they were judged against (an input far off has its own, :func:`typical_by_source`)."""
    typical, own = typical_by_source([(b.source, b.area) for b in blobs if not b.touches_border], cfg.own_size,
                                     cfg.scale_min_pieces)
    pieces: list[Piece] = []
    rejected: list[dict] = []
    on_border = []
    for k, blob in enumerate(blobs):
        if blob.touches_border:
            on_border.append(blob)
        else:
            reason = _blob_reason(blob, own.get(blob.source, typical), cfg)
            if reason is None:
                try:
                    pieces.append(_made_piece(blob, len(pieces), cfg))
                except ValueError as e:
                    reason = str(e)
            if reason is not None:
                rejected.append(_rejection(blob, reason))
        if progress:
            progress("pieces", k + 1, len(blobs))
    chords = [(p.source, float(c)) for p in pieces
              for c in np.linalg.norm(np.roll(p.corners, -1, axis=0) - p.corners, axis=1)]
    side, own_side = typical_by_source(chords, np.sqrt(cfg.own_size), 4 * cfg.scale_min_pieces)
    for blob in on_border:   # judged against the whole pieces: the length of a side, corner to corner
        piece, reason = border_piece(blob, len(pieces), own.get(blob.source, typical),
                                     own_side.get(blob.source, side), cfg)
        if piece is not None:
            pieces.append(piece)
        else:
            rejected.append(_rejection(blob, reason))
    return pieces, rejected, typical


def _rejection(blob: Blob, reason: str) -> dict:
    cx, cy = blob.centroid if blob.boundary is not None and len(blob.boundary) > 2 else (np.nan, np.nan)
    return {"source": blob.source, "centroid": [round(cx, 2), round(cy, 2)], "reason": reason,
            "area": round(blob.area, 1)}


def border_piece(blob: Blob, pid: int, typical: float, side_length: float,
                 cfg: VisionConfig) -> tuple[Piece | None, str]:
    """A blob that reaches the image border kept as a whole piece, or the reason it is cut off.

    In a tight crop a frame piece's straight side can lie along the border.  It is whole when along each
    image side it reaches it runs for a side's length (``side_length``, corner to corner, the median over
    the whole pieces, within ``cfg.border_tolerance``), its area is a piece's, and the piece found has a
    straight side on that border line, corner to corner, and no side of another length.
    """
    cut = "cut off by the image border"
    if not side_length or len(blob.border_runs) > 2:
        return None, cut
    if any(abs(run - side_length) > cfg.border_tolerance * side_length for run in blob.border_runs.values()):
        return None, cut
    if _blob_reason(blob, typical, cfg) is not None:
        return None, cut
    try:
        piece = piece_from_blob(blob, pid, cfg)
    except ValueError:
        return None, cut
    chords = np.linalg.norm(np.roll(piece.corners, -1, axis=0) - piece.corners, axis=1)
    if np.any(np.abs(chords - side_length) > cfg.border_tolerance * side_length):
        return None, cut   # a piece cut short across its body: the sides that meet the border are short
    if all(_flat_on_border(piece, side, blob.boundary, side_length) for side in blob.border_runs):
        return piece, ""
    return None, cut


def _flat_on_border(piece: Piece, image_side: str, boundary: np.ndarray, side_length: float) -> bool:
    """Whether one of the piece's straight sides runs along ``image_side``: both its corners on that line."""
    axis = 1 if image_side in ("top", "bottom") else 0
    line = boundary[:, axis].min() if image_side in ("top", "left") else boundary[:, axis].max()
    tol = 2.0 + 0.03 * side_length
    corners = np.asarray(piece.corners, float)
    for k, s in enumerate(piece.sides):
        a, b = corners[k], corners[(k + 1) % 4]
        if s.kind == "flat" and abs(a[axis] - line) <= tol and abs(b[axis] - line) <= tol:
            return True
    return False


def extract_pieces(sources: list[str], cfg: VisionConfig = VisionConfig(),
                   progress: Callable[[str, int, int], None] | None = None, workers: int = 1,
                   dask_address=None) -> VisionResult:
    """Run the vision stage over image files (Burdea & Wolfson, II-B 1-6).

    Parameters
    ----------
    sources : list of str
        Image paths as the user gave them.
    cfg : VisionConfig
    progress : callable, optional
        Called as ``progress(stage, done, total)``.
    workers : int
        Processes segmenting images (and making their pieces) in parallel; the result is the same.
    dask_address : str or distributed.Client, optional
        Segment each image on this dask.distributed cluster instead (its bytes are sent: the workers need not
        see the files); the result is the same.

    Returns
    -------
    VisionResult
        Pieces and rejected blobs, one error line per unreadable input, warnings (no pieces in an image, the
        same image twice, photos rescaled), the images read.
    """
    errors, warnings, blobs, read = [], [], [], []
    specks = 0
    seen: dict[str, str] = {}
    for src, (found, sp, err, digest, (piece, board)) in zip(sources, segment_scans(sources, cfg, progress, workers,
                                                                                 dask_address)):
        if err is not None:
            errors.append(err)
            continue
        if piece < cfg.min_contrast * board:
            warnings.append(f"{src}: the pieces cannot be told from the background: they differ from it by "
                            f"{piece:.1f} (colour distance, CIELAB), the background itself varies by {board:.1f}")
        if digest in seen:   # the same scan twice would give every piece a twin
            warnings.append(f"{src}: the same image as {seen[digest]}; left out")
            continue
        seen[digest] = src
        specks += sp
        if not found:
            warnings.append(f"{src}: no pieces found")
        blobs += found
        read.append(src)
    pieces, rejected, typical = pieces_from_blobs(blobs, cfg, progress)
    pieces, merged = split_oversized(pieces, cfg.max_piece_ratio, cfg.scale_min_pieces, cfg.own_size)
    rejected += merged
    pieces, backs, twins = set_aside_backs(pieces, cfg.twins) if not cfg.back else (pieces, [], [])
    rejected += backs
    if twins:
        warnings.append(f"the scans show both sides of {len(backs)} pieces ({len(twins)} pairs of scans, found by "
                        "their mirrored outlines): the fronts are solved, the backs listed as rejected; pairs: "
                        + ", ".join(f"{Path(f).name} / {Path(b).name}" for f, b, _ in twins))
    scales = photo_scales(pieces, cfg.scale_tolerance, cfg.scale_min_pieces)
    if scales:
        pieces = [rescaled(p, scales[p.source]) if p.source in scales else p for p in pieces]
        warnings.append("photos at another scale than the rest, their pieces brought to the common one: "
                        + ", ".join(f"{Path(src).name} x{f:.3f}" for src, f in scales.items()))
    checks, notes = plausibility(pieces)
    warnings += notes
    stats = {"vision": {"images": len(read), "blobs": len(blobs), "pieces": len(pieces), "rejected": len(rejected),
                        "dust_specks_removed": specks, "typical_piece_area_px": round(typical, 1),
                        "back": cfg.back, "smoothing": cfg.smoothing,
                        "photo_scales": {src: round(f, 4) for src, f in scales.items()},
                        "shadows_px": {b.source: list(b.shadow) for b in blobs if b.shadow != (0.0, 0.0)},
                        "cut_edge_blobs": dict(Counter(b.source for b in blobs if b.cut_edge)),
                        "two_sided": [{"front": f, "back": b, "pieces": n} for f, b, n in twins], **checks}}
    sol = Solution(puzzles=(), pieces=tuple(pieces), rejected=tuple(rejected), stats=stats)
    return VisionResult(sol, blobs, errors, warnings, read)


# --------------------------------------------------------------- overlay -----

SIDE_COLOURS = {"flat": (40, 120, 255), "tab": (255, 60, 60), "blank": (40, 220, 40)}  # RGB


def draw_overlay(rgb: np.ndarray, pieces: list[Piece], rejected: list[dict], max_side: int = 2000) -> np.ndarray:
    """The scan with what vision found on it.

    Parameters
    ----------
    rgb : ndarray (h, w, 3) uint8
    pieces : list of Piece
        Drawn with their sides by class (flat blue, tab red, blank green), corners and ids.
    rejected : list of dict
        Blobs that are no piece, with their reasons.
    max_side : int
        Shrunk to this many px on its longer side at most.

    Returns
    -------
    ndarray (uint8, RGB)
    """
    img, scale = fit_within(rgb, max_side)
    img = np.ascontiguousarray((img * 0.7).astype(np.uint8))
    thick = max(1, int(round(2 * scale / 0.5)) // 2 + 1)
    font = max(0.4, 0.9 * scale)
    for p in pieces:
        for s in p.sides:
            pts = (s.points / p.scale + p.centroid) * scale
            cv2.polylines(img, [np.round(pts * 16).astype(np.int32)], False, SIDE_COLOURS[s.kind], thick,
                          cv2.LINE_AA, shift=4)
        for c in p.corners * scale:
            cv2.circle(img, tuple(int(v) for v in np.round(c)), thick + 3, (255, 0, 255), -1, cv2.LINE_AA)
        cx, cy = (np.array(p.centroid) * scale).astype(int)
        label = f"{p.id} {p.kind[0].upper()}"
        cv2.putText(img, label, (cx - 20, cy), cv2.FONT_HERSHEY_SIMPLEX, font, (255, 255, 255), 2, cv2.LINE_AA)
    for r in rejected:
        cx, cy = r["centroid"]
        if np.isfinite(cx):
            cv2.putText(img, "rejected: " + r["reason"][:40], (int(cx * scale) - 60, int(cy * scale)),
                        cv2.FONT_HERSHEY_SIMPLEX, font * 0.6, (255, 80, 80), 1, cv2.LINE_AA)
    return img
