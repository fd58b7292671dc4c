"""The cut edge as a second segmentation cue (Burdea & Wolfson, II-B 1).

On a scanner lid a piece's cut edge shows as a thin dark line: the scanner's
light falls on the cut at a slant. The colour distance does not see a white
piece on a white lid, or pale print on it, and where the lid is unevenly lit
it can leak into the lid and join pieces. (On a phone photo's board, the
board's texture and shadows draw lines everywhere: the cue is for lids.) The
lines do not depend on the print: the lid is flooded from the image border
through the gaps between them, and whatever the flood cannot reach is piece.
:func:`with_cut_edges` uses that to cut leaks from the colour blobs and to add
the pieces (or the parts of them) the colour missed, leaving every blob that
already agrees with its cut edge as it was.

On a black board the cut edge of dark print shows the other way: a lighter
line, the card's grey core.  :func:`grown_to_rims` grows blobs out to it
where the colour missed a thick part of a piece, and changes nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..config import check_numbers
from .segment import Segmentation, border_values, disk, hysteresis_mask, is_scanner_lid, typical_area


@dataclass(frozen=True)
class CutEdgeConfig:
    """Parameters of the cut-edge cue; lengths in pixels.

    Attributes
    ----------
    enabled : bool
        Use the cue at all.
    radius : int
        Lines up to about twice this wide are found (a black top-hat with a disk of this radius).
    blur : float
        Gaussian sigma applied to the lightness first, px.
    strength, weak : float
        Hysteresis on the top-hat and Canny's on the gradient: lines reach ``strength`` times the board's
        own (about its 99.5th percentile away from the pieces) and are followed down to ``weak`` times it.
    seal : int
        Gaps in a line narrower than ``2 seal + 1`` do not let the board's flood through.
    min_extent : int
        Line fragments shorter than this (their box's longer side) are specks of the board's texture.
    clear : int
        Pixels farther than this from the colour blobs sample the board's top-hat.
    low, high : float
        A region the flood cannot reach is a piece when its area is this many typical blobs.
    inside : float
        A colour blob lying this fraction or more inside one such piece region is part of it.
    agree : float
        ... and the region replaces the blobs only when they cover less than this fraction of it,
    one : float
        ... or when it is at most this many typical blobs (one piece's size: two are over twice the
        smallest piece) and holds several of them (the print cut one piece apart) or one that nearly
        agrees with it (``near``, ``whole``: pale print at its edge, which only the cut edge shows),
    near, whole : float
        ... one blob covering this fraction of the region, and lying this fraction of itself inside it.
    leak, thick : float, int
        A colour blob with more than ``leak`` of its area in the board's flood, in parts at least
        ``2 thick + 1`` px thick and ``low`` typical blobs large, beside a piece region, has leaked into the
        board: those parts are cut off.
    leak_seal : int
        ... the board flooded for that test through gaps wider than ``2 leak_seal + 1`` only,
    faint : float
        ... and only where the colour distance is under this many times the Otsu threshold.
    missed_thick : int
        A part of a piece region the colour missed counts when an opening of this radius keeps ``min_part``
        px of it (a pale corner is thinner than a blob's leak).
    step : float
        ... and is pale print where it is this much darker than the board (CIELAB L) or this far from the
        board's own colour field (the colour distance): the far board lies under it but for 0.06 % of its
        pixels (a generated lid, uneven light included).
    min_part : int
        Parts of blobs left smaller than this are dropped as dust, px^2 (as ``SegmentConfig.min_speck_area``).
    dark_board : float
        A board darker than this (CIELAB L) is dark: there blobs are grown out to the light line round them
        where the colour missed dark print (:func:`grown_to_rims`),
    rim_strength : float
        ... when that line's top-hat is over this many times the board's level along most of the outer edge
        what it adds reaches (what reaches none lies inside the rim: it is added as it is),
    rim_most : float
        ... and the region is at most this many pieces (the median of the blobs at least half the largest),
    rim_least : float
        ... and at least this many when it holds no blob (a piece wholly as dark as the board).
    """

    enabled: bool = True
    radius: int = 5
    blur: float = 1.5
    strength: float = 2.0
    weak: float = 1.0
    seal: int = 3
    min_extent: int = 25
    clear: int = 7
    low: float = 0.3
    high: float = 2.5
    inside: float = 0.9
    agree: float = 0.7
    one: float = 1.3
    near: float = 0.9
    whole: float = 0.98
    leak: float = 0.15
    thick: int = 8
    leak_seal: int = 7
    faint: float = 2.0
    missed_thick: int = 6
    step: float = 3.0
    min_part: int = 400
    dark_board: float = 15.0
    rim_strength: float = 1.4
    rim_most: float = 1.6
    rim_least: float = 0.7

    def __post_init__(self) -> None:
        check_numbers(self, at_least_one=("radius", "seal", "min_extent", "thick", "leak_seal", "missed_thick"),
                      whole=("clear",),
                      positive=("strength", "weak", "high", "one"))
        if not all(0 < v <= 1 for v in (self.inside, self.agree, self.leak, self.near, self.whole)):
            raise ValueError(f"CutEdgeConfig.inside, agree, leak, near and whole must be over 0 and at most 1, "
                             f"got {self.inside}, {self.agree}, {self.leak}, {self.near}, {self.whole}")


def cut_edge_lines(lightness: np.ndarray, pieces: np.ndarray, cfg: CutEdgeConfig = CutEdgeConfig()
                   ) -> np.ndarray | None:
    """The cut edges of a scan on a pale board: thin dark lines, and steps in lightness.

    A white piece's cut edge is a darker line (a black top-hat finds it); where the print is darker than
    the board, the edge is a step (Canny's edges, one pixel thin, on the lightness). Each is measured
    against the board's own texture.  (On a black board, :func:`grown_to_rims` takes the light lines alone.)

    Parameters
    ----------
    lightness : ndarray (h, w), float32
        CIELAB L of the scan.
    pieces : ndarray (h, w) of bool
        What the colour found; pixels farther than ``cfg.clear`` from it sample the board's own texture.
    cfg : CutEdgeConfig

    Returns
    -------
    ndarray (h, w) of bool, or None
        The lines, specks shorter than ``cfg.min_extent`` removed; None when too little board is seen.
    """
    response = line_response(lightness, pieces, cfg)
    return None if response is None else lines_of(response, cfg)


def lines_of(response: tuple, cfg: CutEdgeConfig = CutEdgeConfig(), steps: bool = True) -> np.ndarray:
    """:func:`cut_edge_lines` from a :func:`line_response`; without the ``steps`` on a dark board, where
    every print is lighter than the board and its steps are the colour blobs' own edges."""
    img, board, tophat, level = response
    lines = hysteresis_mask(tophat, cfg.weak * level, cfg.strength * level)
    if steps:
        grey = np.clip(img * 2.55, 0, 255).astype(np.uint8)
        level = _board_level(cv2.magnitude(cv2.Sobel(grey, cv2.CV_32F, 1, 0), cv2.Sobel(grey, cv2.CV_32F, 0, 1)),
                             board, 1.0)
        lines |= cv2.Canny(grey, cfg.weak * level, cfg.strength * level, L2gradient=True) > 0   # 1 px thin
    lines = lines.astype(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(lines, connectivity=8)
    long_ = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) >= cfg.min_extent
    long_[0] = False
    return long_[np.asarray(lab, np.int32)]


def line_response(lightness: np.ndarray, pieces: np.ndarray, cfg: CutEdgeConfig = CutEdgeConfig(),
                  dark_board: bool = False) -> tuple | None:
    """The lightness blurred, the board's own pixels, the top-hat (black on a pale board; white on a dark
    one, where the card's grey core shows as a lighter line round dark print) and the board's level of it
    (:func:`cut_edge_lines`); None when too little board is seen."""
    img = cv2.GaussianBlur(lightness.astype(np.float32), (0, 0), cfg.blur) if cfg.blur > 0 else lightness
    board = cv2.dilate(pieces.astype(np.uint8), disk(cfg.clear)) == 0
    if board.sum() < 1000:
        return None
    tophat = cv2.morphologyEx(img, cv2.MORPH_TOPHAT if dark_board else cv2.MORPH_BLACKHAT, disk(cfg.radius))
    return img, board, tophat, _board_level(tophat, board, 0.5)


def _board_level(response: np.ndarray, board: np.ndarray, floor: float) -> float:
    """The board's own level of ``response``: 1.8 times its 90th percentile (over a seventh of the board,
    7 times faster) is the 99.5th of the board's texture, even where a tenth of the "board" is pieces the
    colour missed; at least ``floor``."""
    return max(1.8 * float(np.percentile(response[board][::7], 90)), floor)


def board_flood(lines: np.ndarray, typical: float, seal: int = 3, high: float = 2.5) -> np.ndarray:
    """The board: flooded from the image border through the gaps between ``lines`` wider than ``2 seal + 1``.

    Parameters
    ----------
    lines : ndarray (h, w) of bool
        From :func:`cut_edge_lines`.
    typical : float
        The typical blob's area, px^2: a closed region larger than ``high`` of them is board too.
    seal : int
        Half-width of the gaps that do not let the flood through, px.
    high : float

    Returns
    -------
    ndarray (h, w) of bool
    """
    free = cv2.erode((~lines).astype(np.uint8), disk(seal))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
    seeds = stats[:, cv2.CC_STAT_AREA] > high * typical
    seeds[np.unique(border_values(lab))] = True
    seeds[0] = False
    return cv2.dilate(seeds[np.asarray(lab, np.int32)].astype(np.uint8), disk(seal)).astype(bool) & ~lines


def with_cut_edges(seg: Segmentation, cfg: CutEdgeConfig = CutEdgeConfig()) -> Segmentation:
    """The segmentation mended by the cut edges (see the module's text); unchanged off a scanner lid.

    Parameters
    ----------
    seg : Segmentation
        From :func:`jigsolve.vision.segment.segment`.
    cfg : CutEdgeConfig

    Returns
    -------
    Segmentation
        With new ``labels`` where the cue changed anything, and ``mended`` marking the blobs it made or
        changed.
    """
    if not cfg.enabled or not is_scanner_lid(seg.background) or seg.labels.max() == 0:
        return seg
    typical = typical_area(np.bincount(seg.labels.ravel())[1:])
    lines = cut_edge_lines(seg.lab[..., 0], seg.labels > 0, cfg)
    if lines is None or typical <= 0:
        return seg
    faint = seg.distance < cfg.faint * seg.threshold
    board = board_flood(lines | ~faint, typical, cfg.seal, cfg.high)   # nor through print the colour is sure of
    _, regions = cv2.connectedComponents((~board).astype(np.uint8), connectivity=4)
    open_board = board_flood(lines, typical, cfg.leak_seal, cfg.high) & faint
    print_like = (seg.lab[..., 0] < seg.background[0] - cfg.step) | (seg.distance > cfg.step)
    labels = mended(seg.labels, np.asarray(regions, np.int32), open_board, typical, cfg, print_like)
    if labels is seg.labels:
        return seg
    labels = relabelled(labels, cfg.min_part)
    return replace(seg, labels=labels, mended=changed_blobs(seg.labels, labels))


def changed_blobs(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """(after.max() + 1,) bool: the blobs of ``after`` that gained pixels or come from a blob of ``before``
    that lost some."""
    changed = (before > 0) != (after > 0)
    lost = np.zeros(int(before.max()) + 1, bool)
    lost[before[changed & (before > 0)]] = True
    lost[0] = False
    out = np.zeros(int(after.max()) + 1, bool)
    out[after[(changed | lost[before]) & (after > 0)]] = True
    return out


def relabelled(labels: np.ndarray, min_part: int = 0) -> np.ndarray:
    """Each connected part of each label its own label, 1 up, parts under ``min_part`` px dropped; touching
    blobs of two labels stay apart."""
    _, parts = cv2.connectedComponents((labels > 0).astype(np.uint8), connectivity=8)
    key = np.asarray(parts, np.int64) * (int(labels.max()) + 1) + labels
    count = np.bincount(key.ravel())
    return _compact(np.where(count[key] >= min_part, key, 0))


def _compact(key: np.ndarray) -> np.ndarray:
    """Keys renumbered 0, 1, 2 ... in their order (key 0, the board, stays 0), by counting, not sorting."""
    used = np.bincount(key.ravel()) > 0
    used[0] = False
    return np.cumsum(used).astype(np.int32)[key]


def _overlaps(labels: np.ndarray, regions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(blob, region, pixels) of every blob-region pair that share pixels."""
    both = (labels > 0) & (regions > 0)
    width = int(regions.max()) + 1
    count = np.bincount(labels[both].astype(np.int64) * width + regions[both])
    pairs = np.flatnonzero(count)
    return pairs // width, pairs % width, count[pairs]


def mended(labels: np.ndarray, regions: np.ndarray, open_board: np.ndarray, typical: float,
           cfg: CutEdgeConfig = CutEdgeConfig(), print_like: np.ndarray | None = None) -> np.ndarray:
    """The colour blobs mended by the regions the board's flood cannot reach.

    A region is a piece when its area is ``cfg.low`` to ``cfg.high`` typical blobs and it does not reach the
    image border (a dark strip at a scan's edge). A blob beside a piece
    region with over ``cfg.leak`` of itself in the open board loses that part (and its parts become blobs
    of their own). Then a piece region that no blob covers, or whose blobs all lie inside it (``cfg.inside``)
    and cover less than ``cfg.agree`` of it, or are one blob and fragments, or in a region of one piece's
    size are several or one that nearly agrees with it, becomes one blob (:func:`_fills`).
    Every other blob is left as it was.

    Parameters
    ----------
    labels : ndarray (h, w) int
        The colour blobs, 0 the board.
    regions : ndarray (h, w) int
        The connected parts of what the board's flood (:func:`board_flood`) cannot reach, 0 the board.
    open_board : ndarray (h, w) of bool
        The board flooded through wide gaps only (``cfg.leak_seal``), where the colour is faint
        (``cfg.faint``): the flood does not enter a plain piece through a gap in its cut edge, nor a dark
        piece, whose edge shows no darker line.
    typical : float
        The typical blob's area, px^2.
    cfg : CutEdgeConfig
    print_like : ndarray (h, w) of bool, optional
        Pixels that may be pale print: darker than the board, or off its colour, by ``cfg.step``. A region's
        part the blobs leave uncovered counts as a missed part of the piece only within 2 px of them (not a
        pocket of the board); by default everywhere.

    Returns
    -------
    ndarray (h, w) int
        ``labels`` itself when nothing changed, else a new array (blobs need relabelling).
    """
    area = np.bincount(regions.ravel())
    piece = (area >= cfg.low * typical) & (area <= cfg.high * typical)
    piece[border_values(regions)] = False   # the scan's edge
    piece[0] = False
    out = _without_leaks(labels, regions, open_board, piece, typical, cfg)
    blob_area = np.bincount(out.ravel())
    blob, region, count = _overlaps(out, regions)
    missed = _thick_missed(out, regions, piece, cfg, print_like)
    fill = [r for r in np.flatnonzero(piece)
            if _fills(count[mine := region == r], blob_area[blob[mine]], area[r], typical, cfg, bool(missed[r]))]
    if not fill:
        return out
    new = np.zeros(len(area), np.int32)
    new[fill] = int(out.max()) + 1 + np.arange(len(fill))
    return np.where(new[regions] > 0, new[regions], out)


def _thick_missed(labels: np.ndarray, regions: np.ndarray, piece: np.ndarray, cfg: CutEdgeConfig,
                  print_like: np.ndarray | None = None) -> np.ndarray:
    """Per region, whether the blobs leave a thick part of it uncovered (an opening of radius ``cfg.missed_thick``
    keeps at least ``cfg.min_part`` px), most of it ``print_like``: a pale tab, not the rim or halo round a
    blob, nor a pocket of the board (pale print is noisy: pixel by pixel it leaves holes in the part)."""
    missed = (labels == 0) & piece[regions]
    thick = cv2.morphologyEx(missed.astype(np.uint8), cv2.MORPH_OPEN, disk(cfg.missed_thick)) > 0
    if print_like is not None:
        thick &= cv2.dilate((print_like & missed).astype(np.uint8), disk(2)) > 0
    return np.bincount(regions[thick], minlength=len(piece)) >= cfg.min_part


def _fills(inside: np.ndarray, blob_area: np.ndarray, region_area: float, typical: float,
           cfg: CutEdgeConfig, missed: bool = False) -> bool:
    """Whether a piece region becomes one blob, from the pixels each overlapping blob has ``inside`` it and
    their areas: when no blob covers it, or when every blob lies inside it and together they cover less
    than ``cfg.agree`` of it, leave a thick part of it uncovered (``missed``), are one blob with fragments
    (each under ``cfg.low`` typical blobs) beside it, or, in a region of one piece's size (``cfg.one``),
    are several or one that nearly agrees with it (``cfg.near``, ``cfg.whole``): a piece whose pale print
    the colour missed, or that the print cut apart."""
    if not len(inside):
        return True
    if not np.all(inside >= cfg.inside * blob_area):
        return False
    fragments = np.sort(blob_area)[:-1]
    near = inside.sum() >= cfg.near * region_area and inside.sum() >= cfg.whole * blob_area.sum()
    if region_area <= cfg.one * typical and (len(fragments) or near):
        return True
    return bool(inside.sum() < cfg.agree * region_area or missed
                or (len(fragments) and fragments.max() < cfg.low * typical))


def _without_leaks(labels: np.ndarray, regions: np.ndarray, board: np.ndarray, piece: np.ndarray,
                   typical: float, cfg: CutEdgeConfig) -> np.ndarray:
    """``labels`` less the board's part of every blob that has leaked into it, each blob's remaining parts
    relabelled apart; ``labels`` itself if none.

    A blob beside a piece region has leaked when over ``cfg.leak`` of its area lies in thick parts of the
    board (an opening of radius ``cfg.thick``, each part at least ``cfg.low`` typical blobs), when its
    board part reaches the image border, or when it covers most of two piece regions. A thin band along the
    edge alone is a shadow or a halo, which the outline leaves out later; small pockets are the flood
    entering a printed piece's texture."""
    blob_area = np.bincount(labels.ravel())
    blob, region, count = _overlaps(labels, regions)
    beside = np.zeros(len(blob_area), bool)
    beside[blob[piece[region]]] = True
    most = piece[region] & (count > 0.5 * np.bincount(regions.ravel())[region])
    spans = np.bincount(blob[most], minlength=len(blob_area)) >= 2    # over most of two piece regions
    outside = (labels > 0) & board
    thick = cv2.morphologyEx(outside.astype(np.uint8), cv2.MORPH_OPEN, disk(cfg.thick))
    n, parts, stats, _ = cv2.connectedComponentsWithStats(thick, connectivity=8)
    big = stats[:, cv2.CC_STAT_AREA] >= cfg.low * typical
    big[0] = False
    in_thick = labels[big[np.asarray(parts, np.int32)]]
    thick_share = np.bincount(in_thick, minlength=len(blob_area)) / np.maximum(blob_area, 1)
    at_border = np.bincount(border_values(labels)[border_values(outside)], minlength=len(blob_area)) > 0
    leaked = beside & ((thick_share > cfg.leak) | at_border | spans)
    leaked[0] = False
    if not leaked.any():
        return labels
    return relabelled(np.where(leaked[labels] & outside, 0, labels), cfg.min_part)


def grown_to_rims(seg: Segmentation, cfg: CutEdgeConfig = CutEdgeConfig()) -> Segmentation:
    """On a dark board, blobs grown out to the light line round them where the colour missed a thick part.

    Where a piece's print is as dark as the board, the colour distance misses that part of it (and may cut
    the piece into several blobs), but the cut edge shows there as a lighter line (the card's core).  The
    board is flooded from the image border through the gaps in those lines and round the blobs
    (:func:`line_response`, :func:`board_flood`); a region it cannot reach becomes one blob with the blobs
    in it when every blob it touches lies wholly in it, it is at most ``cfg.rim_most`` pieces (a piece: the
    median of the blobs at least half the largest), and what it adds holds a part ``cfg.missed_thick`` thick
    and ``cfg.min_part`` px large (not only the line itself round a blob the colour found whole); a region of
    ``cfg.rim_least`` to ``cfg.rim_most`` pieces that holds none becomes a blob of its own (a piece wholly as
    dark as the board).  Off a dark board, or where
    nothing grows, ``seg`` is returned as it is; grown and new blobs are marked ``mended``.
    """
    if not cfg.enabled or not seg.background[0] < cfg.dark_board or seg.labels.max() == 0:
        return seg
    areas = np.bincount(seg.labels.ravel())
    # a piece's area from the blobs at least half the largest: on a scan of mostly dark pieces the median
    # blob is a part of one
    typical = float(np.median(areas[1:][areas[1:] >= 0.5 * areas[1:].max()]))
    on = seg.labels > 0
    response = line_response(seg.lab[..., 0], on, cfg, dark_board=True)
    if response is None:
        return seg
    board = board_flood(lines_of(response, cfg, steps=False) | on, typical, cfg.seal, cfg.high)
    n, regions, stats, _ = cv2.connectedComponentsWithStats((~board).astype(np.uint8), connectivity=4)
    regions = np.asarray(regions, np.int32)
    labels, grown, fresh = seg.labels, [], len(areas)
    for r, blobs in _whole_blobs(regions, seg.labels, on, areas, stats[:, cv2.CC_STAT_AREA],
                                 (cfg.rim_least * typical, cfg.rim_most * typical), cfg.min_part).items():
        x, y, w, h = stats[r, :4]
        box = (slice(y, y + h), slice(x, x + w))
        largest = max(blobs, key=lambda b: areas[b]) if blobs else None
        added = _thick_addition(regions[box] == r, seg.labels[box], response[2][box], response[3], cfg,
                                tuple(b for b in blobs if b != largest))
        if added is not None:
            labels = seg.labels.copy() if labels is seg.labels else labels
            lab = blobs[0] if blobs else fresh      # a piece wholly as dark as the board: a new blob
            fresh += not blobs
            labels[np.isin(labels, blobs)] = lab
            labels[box][added] = lab
            grown += [lab, *blobs]
    if not grown:
        return seg
    mended = np.zeros(max(len(areas), max(grown) + 1), bool)
    mended[:len(areas)] = False if seg.mended is None else seg.mended
    mended[grown] = True
    return replace(seg, labels=labels, mended=mended)


def _whole_blobs(regions: np.ndarray, labels: np.ndarray, on: np.ndarray, areas: np.ndarray, size: np.ndarray,
                 sizes: tuple[float, float], least: int) -> dict:
    """Region -> the blobs in it, for each region that cuts no blob (every blob it touches lies wholly in it)
    and adds at least ``least`` px to them, of at most ``sizes[1]`` px, or of ``sizes`` px when it holds no
    blob; ``size``: each region's px."""
    pairs, count = np.unique(regions[on].astype(np.int64) * len(areas) + labels[on], return_counts=True)
    region, blob = pairs // len(areas), pairs % len(areas)
    cut = np.zeros(len(size), bool)
    cut[region[count < areas[blob]]] = True
    inside = np.bincount(region, weights=count, minlength=len(size))
    empty = np.bincount(region, minlength=len(size)) == 0
    keep = ~cut & (size <= sizes[1]) & (size - inside >= least) & (~empty | (size >= sizes[0]))
    keep[0] = False
    out: dict = {int(r): [] for r in np.flatnonzero(keep)}
    for r, b in zip(region, blob):
        if keep[r]:
            out[int(r)].append(int(b))
    return out


def _thick_addition(region: np.ndarray, labels: np.ndarray, tophat: np.ndarray, level: float, cfg: CutEdgeConfig,
                    smaller: tuple[int, ...] = ()) -> np.ndarray | None:
    """What a ``region`` (in its box of ``labels``) adds to its blobs (the board's pixels in it), when that holds a part
    ``cfg.missed_thick`` thick and ``cfg.min_part`` px large whose outer edge is mostly a line ``rim_strength``
    times the board's ``level`` in the ``tophat`` (a cut edge, not specks of the board's texture), or that
    touches no outer edge at all (dark print enclosed by the blobs and the rim: a band across the piece that
    cuts it apart, a patch by its flat side); else None.  ``smaller``: the region's blobs but its largest, which
    the growth joins to it and so count as added when what the colour missed is too thin alone (a tab's pale
    tip beyond its dark neck)."""
    added = region & (labels == 0)
    k = disk(cfg.missed_thick)
    thick = cv2.morphologyEx(added.astype(np.uint8), cv2.MORPH_OPEN, k)
    if int(thick.sum()) < cfg.min_part:
        if not smaller:
            return None
        whole = cv2.morphologyEx((added | np.isin(labels, smaller)).astype(np.uint8), cv2.MORPH_OPEN, k)
        if int(whole.sum()) < cfg.min_part:
            return None
        thick = whole & added.astype(np.uint8)   # the rim judged along what the colour missed, as above
    edge = region & ~cv2.erode(region.astype(np.uint8), disk(1)).astype(bool)
    edge &= cv2.dilate(thick, disk(3)).astype(bool)     # the edge of what the colour missed
    if edge.any() and np.mean(tophat[edge] >= cfg.rim_strength * level) < 0.5:
        return None
    return added
