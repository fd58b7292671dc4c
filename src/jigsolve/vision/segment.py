"""Segmentation of a scan into piece blobs (Burdea & Wolfson, II-B 1).

The paper thresholds a backlit image; real scans come on any background, so
the background colour is estimated from the image itself (its margins, then
refined over the whole sheet as a smooth field, for uneven lighting) and
pieces are separated by their colour distance to it, with a threshold chosen
per image (Otsu) and hysteresis, never a fixed grey level.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from scipy import ndimage as ndi
from skimage.filters import threshold_otsu
from skimage.segmentation import watershed
from ..config import check_numbers


@dataclass(frozen=True)
class SegmentConfig:
    """Parameters of segmentation; lengths in pixels unless stated."""

    margin_fraction: float = 0.03      # width of the image margins that sample the background
    background_cells: int = 8          # grid of the smooth background field
    coarse_step: int = 1               # the first threshold and the field are estimated on every so many rows
    #                                    and columns (1: all; a subsample's medians differ by tenths of a Lab
    #                                    unit, which moves a knife-edge corner: blue-9-blackbg)
    blur_sigma: float = 1.0            # denoising before the distance, px
    low_fraction: float = 0.5          # hysteresis: low threshold as a fraction of Otsu's
    min_speck_area: int = 400          # blobs smaller than this are dust, px^2
    open_radius: int = 2               # opening that removes dust and thin bridges, px
    max_hole_fraction: float = 0.02    # holes up to this fraction of the image's typical blob are filled
    split_radius: int = 6              # touching pieces are split where an erosion up to this radius parts them
    split_min_part: float = 0.15       # ... into parts each at least this fraction of the blob
    tint_floor: float = 6.0            # print paler than the threshold but this far from the background in
    #                                    lightness-up or hue (white print on a pale board) is piece; 0: never
    tint_noise: float = 1.5            # ... and this many times the board's own variation (99.9th percentile),
    tint_erode: int = 2                # ... less this many px at its rim (the blur of the cut); used only where
    #                                    white print is within the low threshold of the board's colour
    seal_radius: int = 3               # ... and where it is used, the mask closed by a disc this wide (px): the
    #                                    blend of white and dark print looks like the board, and with the pale
    #                                    mask's rim dropped it cracks a piece from its cut inwards; 0: never
    faint_noise: float = 3.0           # print in the board's colour: below the low threshold, but this many times
    #                                    the board's own variation from it (lighter or of another hue), joins a
    #                                    piece where it is a thick region beside it; 0: never
    faint_width: int = 3               # ... at least this thick (an opening's radius, px): the cut's blur is thinner
    faint_area: float = 0.4            # ... and at most this fraction of the median blob's area
    bay_mouth: float = 0.02            # a bay of board colour whose mouth a disc this wide (a fraction of the
    #                                    typical blob's size) closes, up to max_hole_fraction of it, is print in
    #                                    the board's colour running to the cut, and piece; 0: never

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("background_cells", "coarse_step"), positive=("margin_fraction",))


def disk(radius: int) -> np.ndarray:
    """A disk of ``radius`` px as an OpenCV structuring element ((2 radius + 1) square, uint8)."""
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)


@functools.lru_cache(maxsize=128)
def disk_rectangles(radius: int) -> tuple[tuple[int, int], ...]:
    """:func:`disk` as a union of centred rectangles, each (half width, half height) in px.

    The disk's rows are centred runs that narrow away from its middle row, so for each row width the
    rectangle of that width reaching the last row at least that wide lies inside the disk, and together
    they cover it.
    """
    half = disk(radius).sum(axis=1) // 2
    rows = np.abs(np.arange(len(half)) - radius)
    return tuple((int(w), int(rows[half >= w].max())) for w in np.unique(half))


def erode_disk(image: np.ndarray, radius: int) -> np.ndarray:
    """``cv2.erode(image, disk(radius))``, computed as the minimum of the erosions by the disk's rectangles
    (:func:`disk_rectangles`).

    The same result (a test compares them), about twice as fast at 20 px: OpenCV erodes by a rectangle
    row and column apart, but by a disk pixel by pixel of it.

    Parameters
    ----------
    image : ndarray (h, w), uint8
    radius : int
        px.

    Returns
    -------
    ndarray (h, w), uint8
    """
    out = None
    for w, h in disk_rectangles(radius):
        e = cv2.erode(image, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * w + 1, 2 * h + 1)))
        out = e if out is None else np.minimum(out, e, out=out)
    return out


def border_values(image: np.ndarray) -> np.ndarray:
    """The values along an image's four borders, top, bottom, left, right, as one array."""
    return np.concatenate([image[0], image[-1], image[:, 0], image[:, -1]])


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """CIELAB (L in 0-100) of an RGB uint8 image, float32.

    Parameters
    ----------
    rgb : ndarray (h, w, 3) uint8

    Returns
    -------
    ndarray (h, w, 3) float32
    """
    f = rgb.astype(np.float32)
    np.divide(f, 255.0, out=f)   # in place: one float image, not two (the same values as ``/ 255.0``)
    return cv2.cvtColor(f, cv2.COLOR_RGB2LAB, dst=f)


def margin_pixels(img: np.ndarray, fraction: float) -> np.ndarray:
    """The pixels of the image's margins, ``fraction`` of its smaller side wide, as (n, channels)."""
    h, w = img.shape[:2]
    m = max(2, int(round(fraction * min(h, w))))
    return np.concatenate([img[:m].reshape(-1, img.shape[2]), img[-m:].reshape(-1, img.shape[2]),
                           img[:, :m].reshape(-1, img.shape[2]), img[:, -m:].reshape(-1, img.shape[2])])


def estimate_background(lab: np.ndarray, cfg: SegmentConfig = SegmentConfig()) -> np.ndarray:
    """Background colour (Lab) of a scan: the median of its margins.

    Pieces touching a margin hardly move a median of thousands of pixels;
    a dark strip along one edge (a scanner lid) does not either.

    Parameters
    ----------
    lab : ndarray (h, w, 3)
        The scan in CIELAB.
    cfg : SegmentConfig
        ``margin_fraction`` sets the margins' width.

    Returns
    -------
    ndarray (3,)
        Lab.
    """
    return np.median(margin_pixels(lab, cfg.margin_fraction), axis=0, overwrite_input=True)


def is_scanner_lid(background: np.ndarray, min_lightness: float = 85.0, max_chroma: float = 8.0) -> bool:
    """A white, neutral background (Lab), like a flatbed scanner's lid, under which pieces cast shadows.

    Parameters
    ----------
    background : ndarray (3,)
        Lab.
    min_lightness, max_chroma : float
        Lighter than this, and less coloured (Lab a, b) than this.

    Returns
    -------
    bool
    """
    return bool(background[0] > min_lightness and np.hypot(background[1], background[2]) < max_chroma)


def colour_distance(lab: np.ndarray, background: np.ndarray, stripe: int = 256, darker: bool = True) -> np.ndarray:
    """Euclidean distance in Lab from each pixel to the background: (h, w) float32.

    Parameters
    ----------
    lab : ndarray (h, w, 3)
        The scan in CIELAB.
    background : ndarray (3,) or (h, w, 3)
        One background colour, or a field of them.
    stripe : int
        Rows computed at a time (the temporaries' size; the result does not depend on it).
    darker : bool
        False: a pixel darker than the background counts only by its hue (a
        shadow is the background's own colour, darker).

    Returns
    -------
    ndarray (h, w) float32
    """
    lab, b = np.asarray(lab, np.float32), np.asarray(background, np.float32)
    out = np.empty(lab.shape[:2], np.float32)
    for y in range(0, lab.shape[0], stripe):   # in stripes: the temporaries stay a few MB on any scan
        part = lab[y:y + stripe]
        # OpenCV's kernels and one squaring in place: about twice NumPy's broadcast and einsum, the same values
        other: Any = b[y:y + stripe] if b.ndim == 3 else (*map(float, b), 0.0)
        d = cv2.subtract(part, other)
        if not darker:
            np.maximum(d[..., 0], 0, out=d[..., 0])
        np.multiply(d, d, out=d)
        out[y:y + stripe] = cv2.sqrt(cv2.transform(d, np.ones((1, 3), np.float32))).reshape(part.shape[:2])
    return out


def background_field(lab: np.ndarray, is_background: np.ndarray, cells: int, fallback: np.ndarray,
                     size: tuple[int, int] | None = None, min_pixels: int = 50) -> np.ndarray:
    """A smooth background colour field: the median background colour on a coarse grid, interpolated.

    Parameters
    ----------
    lab : ndarray (h, w, 3)
        The scan in CIELAB, or a regular subsample of it (every k-th row and column): the field is smooth,
        and a median of a subsample is as good an estimate.
    is_background : ndarray (h, w) of bool
        The pixels surely background.
    cells : int
        The coarse grid is cells x cells.
    fallback : ndarray (3,)
        The colour of a grid cell with too few background pixels.
    size : (int, int), optional
        The field's (height, width), the full scan's when ``lab`` is a subsample; default ``lab``'s.
    min_pixels : int
        A grid cell needs more background pixels than this (in ``lab``).

    Returns
    -------
    ndarray (height, width, 3) float32
    """
    h, w = is_background.shape
    grid = np.empty((cells, cells, 3), np.float32)
    ys = np.linspace(0, h, cells + 1).astype(int)
    xs = np.linspace(0, w, cells + 1).astype(int)
    for i in range(cells):
        for j in range(cells):
            sel = is_background[ys[i]:ys[i + 1], xs[j]:xs[j + 1]]
            block = lab[ys[i]:ys[i + 1], xs[j]:xs[j + 1]]
            # channel by channel: each median of a contiguous copy, twice as fast as of the (n, 3) block
            grid[i, j] = ([np.median(block[..., c][sel]) for c in range(3)] if np.count_nonzero(sel) > min_pixels
                          else fallback)
    fh, fw = size if size is not None else (h, w)
    return cv2.resize(grid, (fw, fh), interpolation=cv2.INTER_LINEAR)


def otsu_threshold(image: np.ndarray) -> float:
    """Otsu's threshold of a float image: :func:`skimage.filters.threshold_otsu` with its 256 bins over the
    image's range, the histogram counted by OpenCV (5 times faster on a scan; a test compares them).

    Parameters
    ----------
    image : ndarray (h, w) float32

    Returns
    -------
    float
        The centre of the bin that best splits the image's values in two.
    """
    img = np.ascontiguousarray(image, np.float32)
    lo, hi = np.float32(img.min()), np.float32(img.max())
    if lo == hi:
        return float(lo)
    # np.histogram's last bin holds the maximum; OpenCV's upper range is open, so it ends just past it
    counts = cv2.calcHist([img], [0], None, [256], [float(lo), float(np.nextafter(hi, np.float32(np.inf)))])
    edges = np.linspace(lo, hi, 257, dtype=np.float32)
    return float(threshold_otsu(hist=(counts.ravel(), (edges[:-1] + edges[1:]) / 2)))


def hysteresis_mask(image: np.ndarray, low: float, high: float) -> np.ndarray:
    """Pixels above ``low`` connected (4-neighbours) to a pixel above ``high``.

    The same as :func:`skimage.filters.apply_hysteresis_threshold`, with OpenCV's
    connected components: about 3 times faster on a scan (a test compares them).

    Parameters
    ----------
    image : ndarray (h, w)
    low, high : float
        The two thresholds.

    Returns
    -------
    ndarray (h, w) of bool
    """
    n, found = cv2.connectedComponents((image > low).astype(np.uint8), connectivity=4)
    labels = np.asarray(found, np.int32)   # OpenCV's stubs type it as Mat, of any number
    keep = np.bincount(labels[image > high], minlength=n) > 0
    keep[0] = False
    return keep[labels]


def white_hides(background: np.ndarray, low: float) -> bool:
    """True when white print is within ``low`` of the board's colour: the threshold cannot see it.

    Parameters
    ----------
    background : ndarray (3,)
        The board's colour, CIELAB.
    low : float
        The hysteresis' low threshold on the colour distance.

    Returns
    -------
    bool
    """
    return bool(np.linalg.norm(np.asarray(background, float) - (100.0, 0.0, 0.0)) < low)


def tinted_mask(lab: np.ndarray, field: np.ndarray, dist: np.ndarray, threshold: float,
                cfg: SegmentConfig) -> np.ndarray:
    """The pale parts of the pieces: print close to the board's colour that is not its shadow.

    White print on a pale board lies below the hysteresis' low threshold and
    cuts a piece apart.  Pixels brighter than the board, or of another hue,
    by more than the board's own variation (a shadow is darker, of the same
    hue) are piece when they join a sure piece pixel; the rim of that mask is
    dropped, since there it is the blur of the cut.

    Parameters
    ----------
    lab : ndarray (h, w, 3)
        The scan in CIELAB.
    field : ndarray (h, w, 3)
        The board's colour field.
    dist : ndarray (h, w)
        The colour distance to ``field``.
    threshold : float
        The Otsu threshold on ``dist``: pixels above it are surely piece.
    cfg : SegmentConfig

    Returns
    -------
    ndarray (h, w) of bool
    """
    lift = colour_distance(lab, field, darker=False)
    k = disk(cfg.tint_erode)
    noise = board_noise(lift, dist, threshold, cfg.tint_erode)
    mask = hysteresis_mask(lift, max(cfg.tint_floor, cfg.tint_noise * noise), threshold)
    del lift
    return cv2.erode(mask.astype(np.uint8), k).astype(bool)


def typical_area(areas: np.ndarray) -> float:
    """The median area of the blobs over 5 % of the largest one's (dust left out); 0 without blobs.

    Parameters
    ----------
    areas : ndarray (n,)
        The blobs' areas, px^2.

    Returns
    -------
    float
    """
    big = areas[areas > 0.05 * areas.max()] if len(areas) else areas
    return float(np.median(big)) if len(big) else 0.0


def board_noise(lift: np.ndarray, dist: np.ndarray, threshold: float, erode: int) -> float:
    """The board's own variation, away from the pieces and their blur.

    Parameters
    ----------
    lift : ndarray (h, w)
        The colour distance to the board, lighter or of another hue only (:func:`colour_distance`, darker False).
    dist : ndarray (h, w)
        The colour distance to the board.
    threshold : float
        The Otsu threshold on ``dist``: the board is taken where ``dist`` is under a quarter of it.
    erode : int
        ... eroded 4 times by a disc of this radius (px), off the pieces' blur.

    Returns
    -------
    float
        The 99.9th percentile of ``lift`` there (CIELAB units); 0 without such pixels.
    """
    k = disk(erode)
    far = cv2.erode((dist < 0.25 * threshold).astype(np.uint8), k, iterations=4).astype(bool)
    # the selection is a copy of its own: the percentile may reorder it in place (the same value, one copy less)
    return float(np.percentile(lift[far], 99.9, overwrite_input=True)) if far.any() else 0.0


def faint_print(lab: np.ndarray, field: np.ndarray, dist: np.ndarray, mask: np.ndarray, threshold: float,
                low: float, cfg: SegmentConfig) -> np.ndarray:
    """Print in the board's colour that bites into a piece: the regions to add to ``mask``.

    Pink print on a pink board, or pale print on a pale one, lies below the
    hysteresis' low threshold, and the outline cuts into the piece there.  Yet
    it stands from the board by several times the board's own variation.  Such
    pixels (lighter than the board or of another hue: a shadow is darker, of
    the same hue) are kept where they form a region at least
    ``cfg.faint_width`` px thick (the blur along every cut is thinner), beside
    exactly one blob and smaller than ``cfg.faint_area`` of a blob.

    Parameters
    ----------
    lab, field : ndarray (h, w, 3)
        The scan and the board's colour field, CIELAB.
    dist : ndarray (h, w)
        The colour distance to ``field``.
    mask : ndarray (h, w) of bool
        The pieces found by the thresholds.
    threshold, low : float
        The Otsu threshold and the hysteresis' low one.
    cfg : SegmentConfig

    Returns
    -------
    ndarray (h, w) of bool
        The pixels to add (none when the board's variation leaves no room under ``low``).
    """
    add = np.zeros(mask.shape, bool)
    if cfg.faint_noise <= 0:
        return add
    lift = colour_distance(lab, field, darker=False)
    level = max(cfg.tint_floor, cfg.faint_noise * board_noise(lift, dist, threshold, cfg.tint_erode))
    if level >= low:
        return add
    faint = (lift > level) & ~mask
    del lift
    k = disk(cfg.faint_width)
    thick = cv2.morphologyEx(faint.astype(np.uint8), cv2.MORPH_OPEN, k)
    n, cc, stats, _ = cv2.connectedComponentsWithStats(thick, connectivity=8)
    if n <= 1:
        return add
    _, blobs, blob_stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    limit = cfg.faint_area * typical_area(blob_stats[1:, cv2.CC_STAT_AREA])
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] > limit:
            continue
        x, y, w, h = stats[i, :4]
        sl = (slice(max(0, y - cfg.faint_width - 2), y + h + cfg.faint_width + 2),
              slice(max(0, x - cfg.faint_width - 2), x + w + cfg.faint_width + 2))
        grown = cv2.dilate((cc[sl] == i).astype(np.uint8), k).astype(bool)
        if len(np.unique(blobs[sl][grown & mask[sl]])) != 1:
            continue
        add[sl] |= grown & (faint[sl] | (cc[sl] == i))
    return add


def fill_small_holes(mask: np.ndarray, max_fraction: float) -> np.ndarray:
    """Fill holes smaller than ``max_fraction`` of the median blob area.

    Handwritten numbers and print make small holes; a blank whose narrow mouth
    a shadow has bridged makes a large one, which must stay open so that the
    boundary can follow the blank.

    Parameters
    ----------
    mask : ndarray (h, w) of bool
        The pieces.
    max_fraction : float
        Holes up to this fraction of the median blob's area are filled.

    Returns
    -------
    ndarray (h, w) of bool
    """
    # The holes: background (4-connected, as scipy's binary_fill_holes) that does not reach the image's edge;
    # by OpenCV's connected components, about 4 times faster than the fill on a scan.  Each hole is one
    # component of the background, so its area comes from the same labelling.
    n, found, hole_stats, _ = cv2.connectedComponentsWithStats((~mask).astype(np.uint8), connectivity=4)
    outside = np.asarray(found, np.int32)   # OpenCV's stubs type it as Mat, of any number
    reaches = np.zeros(n, bool)
    reaches[np.unique(border_values(outside))] = True
    reaches[0] = True   # label 0 is the mask itself
    holes = ~reaches[outside]
    filled = mask | holes
    if not holes.any():
        return filled
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    limit = max_fraction * typical_area(stats[1:, cv2.CC_STAT_AREA])
    keep_open = ~reaches & (hole_stats[:, cv2.CC_STAT_AREA] > limit)
    if keep_open.any():
        filled[keep_open[outside]] = False
    return filled


def sealed_bays(mask: np.ndarray, mouth: float, max_fraction: float) -> np.ndarray:
    """Bays of the board's colour that open out of a piece by a narrow mouth: the regions to add to ``mask``.

    A stripe of print in the board's colour that runs to the cut (pale blue on a pale mint board, owl-300)
    leaves a bay in the mask whose mouth is only as wide as the cut's blur; the outline dives in round it, and
    what lies beyond hangs on by a neck that the drop shadow's removal or a corner cuts off.  A bay that a
    closing by a disc of ``mouth`` times the typical blob's size seals, no larger than ``max_fraction`` of
    that blob and beside exactly one blob, is taken for piece, with its mouth: a blank's mouth is several
    times wider, and a pocket between two pieces lies beside both.

    Parameters
    ----------
    mask : ndarray (h, w) of bool
        The pieces, their holes filled (:func:`fill_small_holes`).
    mouth : float
        The disc's radius as a fraction of the typical blob's size (the square root of its area).
    max_fraction : float
        The largest bay, as a fraction of the typical blob's area.

    Returns
    -------
    ndarray (h, w) of bool
        The pixels to add.
    """
    add = np.zeros(mask.shape, bool)
    _, blobs, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    typical = typical_area(stats[1:, cv2.CC_STAT_AREA])
    r = int(round(mouth * np.sqrt(typical)))
    if r < 1:
        return add
    closed = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, disk(r))
    board = cv2.copyMakeBorder(closed, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    cv2.floodFill(board, None, (0, 0), 1, flags=4)   # the board reached from outside: what stays 0 is enclosed
    enclosed = board[1:-1, 1:-1] == 0
    if not enclosed.any():
        return add
    closed = closed.astype(bool)
    _, bays, bay_stats, _ = cv2.connectedComponentsWithStats(enclosed.astype(np.uint8), connectivity=4)
    small = bay_stats[:, cv2.CC_STAT_AREA] <= max_fraction * typical
    small[0] = False   # label 0: the closed mask and the board round it
    k = disk(r + 1)
    for i in np.flatnonzero(small):
        x, y, w, h = bay_stats[i, :4]
        sl = (slice(max(0, y - r - 1), y + h + r + 1), slice(max(0, x - r - 1), x + w + r + 1))
        bay = bays[sl] == i
        near = cv2.dilate(bay.astype(np.uint8), k).astype(bool)
        if len(np.unique(blobs[sl][near & mask[sl]])) == 1:
            add[sl] |= bay | (near & closed[sl] & ~mask[sl])
    return add


def split_touching(labels: np.ndarray, max_radius: int, min_part: float) -> np.ndarray:
    """Split blobs made of pieces that touch slightly.

    A blob is split when eroding it by a disc of radius up to ``max_radius``
    px parts it into two or more pieces of at least ``min_part`` of its area;
    the parts then grow back by a watershed on the distance to the background.

    Parameters
    ----------
    labels : ndarray (h, w) int32
        0 background, 1.. the blobs.
    max_radius : int
        The largest erosion tried, px.
    min_part : float
        Each part at least this fraction of its blob's area.

    Returns
    -------
    ndarray (h, w) int32
        The blobs, split ones numbered anew.
    """
    out = np.zeros_like(labels)
    nxt = 1
    for lab, sl in enumerate(ndi.find_objects(labels), start=1):
        if sl is None:
            continue
        sl = tuple(slice(max(0, s.start - 1), s.stop + 1) for s in sl)
        mask = labels[sl] == lab
        area = mask.sum()
        parts = None
        for r in range(2, max_radius + 1, 2):
            eroded = cv2.erode(mask.astype(np.uint8), disk(r))
            if cv2.connectedComponents(eroded, connectivity=8)[0] <= 2:   # one part: no split; 6x cheaper
                continue
            n, cc, st, _ = cv2.connectedComponentsWithStats(eroded, connectivity=8)
            big = [i for i in range(1, n) if st[i, cv2.CC_STAT_AREA] >= min_part * area]
            if len(big) >= 2:
                markers = np.zeros(mask.shape, np.int32)
                for j, i in enumerate(big, start=1):
                    markers[cc == i] = j
                parts = watershed(-ndi.distance_transform_edt(mask), markers, mask=mask)
                break
        region = out[sl]
        if parts is None:
            region[mask] = nxt
            nxt += 1
        else:
            for j in range(1, parts.max() + 1):
                region[parts == j] = nxt
                nxt += 1
    return out


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Result of :func:`segment`: the distance image, the threshold and the labelled blobs."""

    distance: np.ndarray   # (h, w) float32, colour distance to the background
    threshold: float       # Otsu threshold on ``distance``
    labels: np.ndarray     # (h, w) int32, 0 = background
    lab: np.ndarray        # (h, w, 3) float32, the (denoised) image in CIELAB
    background: np.ndarray  # (3,) Lab, the margins' median
    specks: int            # blobs removed as dust
    mended: np.ndarray | None = None   # (labels.max() + 1,) bool: blobs the cut edges made or changed


def contrast(seg: Segmentation) -> tuple[float, float]:
    """How far the pieces stand from the board, and how much the board itself varies.

    Parameters
    ----------
    seg : Segmentation

    Returns
    -------
    (piece, board) : (float, float)
        The median colour distance (CIELAB) of the pixels above the threshold
        and the 99th percentile of those below half of it; a scan whose
        ``piece`` is not several times ``board`` shows no pieces one can find.
    """
    d, t = seg.distance[::2, ::2], seg.threshold   # a regular subsample: the same median and percentile
    above, below = d[d > t], d[d < 0.5 * t]
    return (float(np.median(above, overwrite_input=True)) if above.size else 0.0,
            float(np.percentile(below, 99, overwrite_input=True)) if below.size else 0.0)


def segment(rgb: np.ndarray, cfg: SegmentConfig = SegmentConfig()) -> Segmentation:
    """Separate the pieces of a scan from its background.

    Parameters
    ----------
    rgb : ndarray of shape (h, w, 3), uint8
    cfg : SegmentConfig

    Returns
    -------
    Segmentation
        Holes are filled (piece backs carry handwritten numbers), dust below
        ``cfg.min_speck_area`` px^2 removed and counted, and pieces that touch
        by a thin bridge separated by a small opening.
    """
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"need an RGB image of shape (h, w, 3), got {rgb.shape}")
    lab = to_lab(cv2.GaussianBlur(rgb, (0, 0), cfg.blur_sigma) if cfg.blur_sigma > 0 else rgb)
    bg = estimate_background(lab, cfg)
    # Refine: the background as a smooth field over the pixels that are surely background.  Both are
    # estimates over many pixels, so every coarse_step-th row and column gives them (issue 22).
    coarse = np.ascontiguousarray(lab[::cfg.coarse_step, ::cfg.coarse_step])
    rough = colour_distance(coarse, bg)
    sure = rough < 0.5 * otsu_threshold(rough)
    field = background_field(coarse, sure, cfg.background_cells, bg, lab.shape[:2], 50 // cfg.coarse_step ** 2)
    del rough, sure, coarse
    dist = colour_distance(lab, field)
    t = otsu_threshold(dist)
    mask = hysteresis_mask(dist, cfg.low_fraction * t, t)
    if cfg.tint_floor > 0 and white_hides(bg, cfg.low_fraction * t):
        mask |= tinted_mask(lab, field, dist, t, cfg)
        if cfg.seal_radius > 0:
            mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, disk(cfg.seal_radius)).astype(bool)
    mask |= faint_print(lab, field, dist, mask, t, cfg.low_fraction * t, cfg)
    del field
    mask = fill_small_holes(mask, cfg.max_hole_fraction)
    if cfg.bay_mouth > 0:
        mask |= sealed_bays(mask, cfg.bay_mouth, cfg.max_hole_fraction)
    if cfg.open_radius > 0:
        k = disk(cfg.open_radius)
        mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, k).astype(bool)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < cfg.min_speck_area)
    small = small[small > 0]
    if len(small):
        labels[np.isin(labels, small)] = 0
        _, labels = cv2.connectedComponents((labels > 0).astype(np.uint8), connectivity=8)
    labels = split_touching(labels.astype(np.int32, copy=False), cfg.split_radius, cfg.split_min_part)
    return Segmentation(dist, t, labels, lab, bg, int(len(small)))
