"""Simulated scans: loose pieces laid on a background and imaged like a flatbed scanner.

A piece's pose on a sheet is a rigid motion (a mirror too, for scans of piece
backs).  Rendering is anti-aliased by supersampling, then the sheet gets the
scanner's imperfections: blur, uneven lighting, sensor noise and JPEG
artefacts.  All amounts are in pixels or in grey levels out of 255.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from shapely.geometry import Polygon
from shapely.ops import unary_union

# Background colours (RGB) as measured on the real scans in ../shared/data (median of the image margins).
BACKGROUNDS = {
    "black": (8, 8, 8),              # toystory-48, horses-numbered-104
    "white": (245, 247, 242),        # blue-9-300dpi (scanner lid)
    "darkgrey": (72, 70, 69),        # atsmon-varon-572
    "green": (130, 245, 28),         # bluesclues-24
    "lightgreen": (201, 248, 168),   # starwars-48-green
    "pink": (221, 93, 156),          # pokemon-pink
    "lightblue": (99, 185, 212),     # tart-324
    "turquoise": (97, 182, 204),     # shining-500
    "greyblue": (149, 176, 171),     # animals-513
    "mint": (182, 213, 207),         # owl-300
}
PICTURES = ("plain", "astronaut", "coffee", "chelsea", "rocket", "hubble")
FRONT_CARD = (236, 236, 230)  # plain white puzzle, RGB
BACK_CARD = (205, 203, 196)   # grey cardboard back, RGB
CORE_CARD = (150, 148, 142)   # the card's core, seen at its cut edge, RGB


def parse_colour(text: str) -> tuple[int, int, int]:
    """An RGB triple from a name in :data:`BACKGROUNDS` or ``#RRGGBB``."""
    t = text.strip().lower()
    if t in BACKGROUNDS:
        return BACKGROUNDS[t]
    if t.startswith("#") and len(t) == 7:
        try:
            return tuple(int(t[i:i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]
        except ValueError:
            pass
    raise ValueError(f"unknown colour {text!r}: use one of {', '.join(BACKGROUNDS)} or #RRGGBB")


@dataclass(frozen=True)
class ScanConfig:
    """How the pieces are scanned.

    ``px`` is the length of a grid cell (a piece without its tabs) in
    pixels; ``noise`` scales every degradation at once (0 gives clean,
    aliased-free renders; 1 the defaults below).
    """

    px: float = 250.0
    per_sheet: int = 12
    background: str = "black"
    picture: str = "plain"
    back: bool = False
    noise: float = 1.0
    blur_sigma: float = 0.7        # optical blur, px
    sensor_noise: float = 4.5      # std of additive noise, grey levels
    lighting: float = 0.06         # peak-to-peak relative gain across the sheet
    jpeg_quality: int = 88         # JPEG round trip; 0 disables
    rim_darkening: float = 0.25    # the cut edge: pale print darker by this fraction of its brightness, fading
                                   # over 1.5 px inwards (the cue on a scanner lid)
    rim_core: float = 0.7          # ... dark print this fraction of the way to the card's grey core (CORE_CARD),
                                   # lighter: as on the real scans on black; print in between a blend of the two
    gap: float = 0.12              # least gap between pieces, in cells
    shadow: float = 0.0            # a drop shadow this long beside each piece, px (a phone photo lit from one
    shadow_angle: float = 180.0    # ... side), cast this way (degrees on screen, 0 = +x, 90 = down)
    shadow_darkness: float = 0.45  # ... taking this fraction of the board's brightness
    supersample: int = 4

    def __post_init__(self) -> None:
        if not 40 <= self.px <= 2000:
            raise ValueError(f"px must be between 40 and 2000 pixels per piece, got {self.px:g}")
        if self.per_sheet < 1:
            raise ValueError(f"per-sheet must be at least 1, got {self.per_sheet}")
        if not 0 <= self.noise <= 10:   # NaN too
            raise ValueError(f"noise must be 0 to 10, got {self.noise:g}")
        if not 0 <= self.shadow <= 0.25 * self.px:
            raise ValueError(f"shadow must be 0 to a quarter of a piece ({0.25 * self.px:g} px), got {self.shadow:g}")
        if not 0 <= self.shadow_darkness <= 1:
            raise ValueError(f"shadow darkness must be 0 to 1, got {self.shadow_darkness:g}")
        if self.picture not in PICTURES:
            raise ValueError(f"unknown picture {self.picture!r}: use one of {', '.join(PICTURES)}")
        parse_colour(self.background)


def load_picture(name: str) -> np.ndarray | None:
    """An RGB picture to print on the pieces, from scikit-image's bundled samples."""
    if name == "plain":
        return None
    from skimage import data

    img = {"hubble": data.hubble_deep_field}.get(name, getattr(data, name, None))()
    return np.ascontiguousarray(img[..., :3])


def picture_map(picture_shape: tuple[int, ...], width: float, height: float) -> np.ndarray:
    """2 x 3 map from puzzle pixels (a ``width`` x ``height`` picture) into a printed picture,
    scaled to fit it and centred, so the print covers the whole puzzle."""
    ph, pw = picture_shape[:2]
    s = min(pw / width, ph / height)
    return np.array([[s, 0.0, (pw - s * width) / 2], [0.0, s, (ph - s * height) / 2]])


def rigid_pose(theta: float, mirror: bool, centre_from: np.ndarray, centre_to: np.ndarray) -> np.ndarray:
    """2 x 3 matrix: rotate by ``theta`` (radians, clockwise on screen) about ``centre_from``,
    mirrored left-right first when ``mirror``, and move it to ``centre_to``."""
    c, s = np.cos(theta), np.sin(theta)
    A = np.array([[c, -s], [s, c]])
    if mirror:
        A = A @ np.diag([-1.0, 1.0])
    return np.hstack([A, (centre_to - A @ centre_from)[:, None]])


def invert_pose(T: np.ndarray) -> np.ndarray:
    """The inverse of a 2 x 3 affine pose."""
    A_inv = np.linalg.inv(T[:, :2])
    return np.hstack([A_inv, (-A_inv @ T[:, 2])[:, None]])


def apply_pose(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Points (n, 2) moved by a 2 x 3 affine pose."""
    return pts @ T[:, :2].T + T[:, 2]


def shelf_layout(sizes: np.ndarray, gap: float, rng: np.random.Generator,
                 per_row: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Lay boxes of (w, h) in rows with random gaps; return top-left corners and the sheet size.

    Boxes never overlap: each row's height is that of its tallest box, and
    every box is shifted only within its own slot.
    """
    n = len(sizes)
    pos = np.zeros((n, 2))
    y, width = gap, 0.0
    for start in range(0, n, per_row):
        idx = range(start, min(n, start + per_row))
        row_h = max(sizes[i][1] for i in idx)
        x = gap * rng.uniform(1.0, 2.0)
        for i in idx:
            pos[i] = (x, y + rng.uniform(0.0, row_h - sizes[i][1]))
            x += sizes[i][0] + gap * rng.uniform(1.0, 2.5)
        width = max(width, x)
        y += row_h + gap * rng.uniform(1.0, 2.0)
    return pos, (int(np.ceil(width + gap)), int(np.ceil(y + gap)))


def _largest(geom):
    """The largest polygon of a shapely (multi)polygon."""
    return max(getattr(geom, "geoms", [geom]), key=lambda g: g.area)


def coverage(outline: np.ndarray, shape: tuple[int, int], supersample: int) -> np.ndarray:
    """Fraction of each pixel covered by the polygon ``outline`` (pixel coordinates), in [0, 1]."""
    h, w = shape
    S = supersample
    # Pixel (x, y) spans [x - 0.5, x + 0.5]; sub-pixel m's centre sits at (m + 0.5) / S - 0.5.
    sub = (outline + 0.5) * S - 0.5
    # fillPoly also paints the sub-pixels its boundary passes through, which would grow the
    # piece by half a sub-pixel all round: draw the outline moved inward by that much.
    shrunk = Polygon(sub).buffer(-0.5, join_style="mitre")
    if not shrunk.is_empty:
        sub = np.asarray(_largest(shrunk).exterior.coords)
    big = np.zeros((h * S, w * S), np.uint8)
    cv2.fillPoly(big, [np.round(sub * 16).astype(np.int32)], 255, lineType=cv2.LINE_8, shift=4)
    return cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0


def _smooth_field(rng: np.random.Generator, shape: tuple[int, int], cells: int = 4) -> np.ndarray:
    """A smooth random field in [-1, 1] (low-order variation across the sheet)."""
    coarse = rng.uniform(-1, 1, (cells, cells)).astype(np.float32)
    return cv2.resize(coarse, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC).clip(-1, 1)


def cast_shadow(sheet: np.ndarray, outline_src: np.ndarray, cfg: ScanConfig) -> None:
    """Darken ``sheet`` (float32 RGB, in place) where the piece's silhouette swept along the shadow falls; the
    piece is painted over it afterwards, so that only the band beside it shows (vision.shadow's model)."""
    if cfg.shadow <= 0 or cfg.shadow_darkness <= 0:
        return
    a = np.radians(cfg.shadow_angle)
    v = cfg.shadow * np.array([np.cos(a), np.sin(a)])
    steps = max(1, int(np.ceil(cfg.shadow)))
    swept = unary_union([Polygon(outline_src + v * t / steps).buffer(0) for t in range(steps + 1)])
    swept = _largest(swept)
    x0, y0 = np.maximum(np.floor(np.asarray(swept.bounds[:2])).astype(int) - 4, 0)
    x1 = min(int(np.ceil(swept.bounds[2])) + 5, sheet.shape[1])
    y1 = min(int(np.ceil(swept.bounds[3])) + 5, sheet.shape[0])
    alpha = coverage(np.asarray(swept.exterior.coords)[:-1] - (x0, y0), (y1 - y0, x1 - x0), cfg.supersample)
    alpha = cv2.GaussianBlur(alpha, (0, 0), 1.0)   # a soft edge, as a real shadow's
    sheet[y0:y1, x0:x1] *= (1.0 - cfg.shadow_darkness * alpha)[..., None]


def render_piece(sheet: np.ndarray, outline_src: np.ndarray, pose_inv: np.ndarray, colour: np.ndarray | None,
                 picture: np.ndarray | None, pic_map: np.ndarray | None, cfg: ScanConfig,
                 rng: np.random.Generator) -> None:
    """Paint one piece onto ``sheet`` (float32 RGB, modified in place).

    ``outline_src`` is the outline in sheet pixels, ``pose_inv`` maps sheet
    pixels to puzzle pixels and ``pic_map`` puzzle pixels to picture pixels
    (for sampling the printed picture).
    """
    x0, y0 = np.floor(outline_src.min(axis=0)).astype(int) - 3
    x1, y1 = np.ceil(outline_src.max(axis=0)).astype(int) + 4
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(x1, sheet.shape[1]), min(y1, sheet.shape[0])
    h, w = y1 - y0, x1 - x0
    alpha = coverage(outline_src - (x0, y0), (h, w), cfg.supersample)
    if picture is not None:
        # Sheet pixel -> puzzle pixel -> picture pixel, sampled by OpenCV's inverse map.
        M = pose_inv.copy()
        M[:, 2] += M[:, :2] @ np.array([x0, y0], float)
        M = np.hstack([pic_map[:, :2] @ M[:, :2], (pic_map[:, :2] @ M[:, 2] + pic_map[:, 2])[:, None]])
        tex = cv2.warpAffine(picture, M, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                             borderMode=cv2.BORDER_REFLECT).astype(np.float32)
    else:
        grain = cv2.GaussianBlur(rng.standard_normal((h, w), dtype=np.float32), (0, 0), 1.2) * 20.0 * cfg.noise
        tex = colour[None, None, :] + grain[..., None]
    if (cfg.rim_darkening > 0 or cfg.rim_core > 0) and cfg.noise > 0:
        inside = cv2.distanceTransform((alpha > 0.5).astype(np.uint8), cv2.DIST_L2, 3)
        fade = np.exp(-inside / 1.5)[..., None]
        # The card's core at the cut: pale print's edge darker, dark print's lighter, in between a blend by
        # the print's brightness (over 180 grey levels as darkened alone: white fronts and grey backs).
        dark = np.clip((180.0 - tex.mean(axis=2, keepdims=True)) / 120.0, 0.0, 1.0)
        tex = ((1.0 - dark) * (tex * (1.0 - cfg.rim_darkening * fade))
               + dark * (tex + (np.asarray(CORE_CARD, np.float32) - tex) * (cfg.rim_core * fade)))
    region = sheet[y0:y1, x0:x1]
    a = alpha[..., None]
    region[:] = region * (1 - a) + tex * a


def degrade(sheet: np.ndarray, cfg: ScanConfig, rng: np.random.Generator) -> np.ndarray:
    """The scanner's imperfections on a float RGB sheet; returns uint8 RGB."""
    k = cfg.noise
    if k > 0:
        gain = 1.0 + 0.5 * cfg.lighting * k * _smooth_field(rng, sheet.shape[:2])
        sheet = sheet * gain[..., None]
        if cfg.blur_sigma > 0:
            sheet = cv2.GaussianBlur(sheet, (0, 0), cfg.blur_sigma * k)
        noise = rng.standard_normal(sheet.shape, dtype=np.float32)
        noise *= cfg.sensor_noise * k
        sheet += noise
    out = np.clip(np.round(sheet), 0, 255).astype(np.uint8)
    if k > 0 and cfg.jpeg_quality > 0:
        ok, buf = cv2.imencode(".jpg", out[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(cfg.jpeg_quality)])
        out = np.asarray(cv2.imdecode(buf, cv2.IMREAD_COLOR), np.uint8)[..., ::-1]
    return out
