"""Reading scans: any size, depth and mode that decodes, refused by name otherwise.

The pixel count is read from the file's header before anything is decoded,
so a scan too large for the machine is refused at once instead of filling
the memory (``max_pixels``).  Decoding is OpenCV's, with Pillow as the
fallback for what OpenCV cannot read (some TIFF and palette variants); every
result is 8-bit RGB.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import sys
import threading
import warnings
from pathlib import Path

import cv2
import numpy as np

DEFAULT_MAX_PIXELS = 150_000_000   # a 1200 dpi A4 scan is 140 megapixels


def read_bytes(path: str) -> bytes:
    """The file's bytes; ValueError naming the file when it cannot be read."""
    p = Path(path)
    try:
        if p.is_dir():
            raise ValueError(f"{path}: is a folder, not an image")
        return p.read_bytes()
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except OSError as e:
        raise ValueError(f"{path}: cannot be read ({e.strerror or e})") from None


def header_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from the image header without decoding the pixels, or None when Pillow cannot tell."""
    from PIL import Image

    limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None   # only the header is read: size is ours to judge
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(io.BytesIO(data)) as im:
                return int(im.size[0]), int(im.size[1])
    except Exception:  # noqa: BLE001 - any header Pillow does not know: OpenCV decides below
        return None
    finally:
        Image.MAX_IMAGE_PIXELS = limit


class _QuietStderr:
    """Send what C libraries write to the standard error to /dev/null while any thread is inside: the caller
    reports.  The descriptor is the process's, so threads share one redirection (the first in saves it, the
    last out restores it); each saving and restoring its own would leave it on /dev/null when they overlap."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._inside = 0
        self._saved: int | None = None

    @contextlib.contextmanager
    def __call__(self):
        with self._lock:
            if self._inside == 0:
                self._saved = self._redirect()
            self._inside += 1
        try:
            yield
        finally:
            with self._lock:
                self._inside -= 1
                if self._inside == 0 and self._saved is not None:
                    os.dup2(self._saved, 2)
                    os.close(self._saved)
                    self._saved = None

    @staticmethod
    def _redirect() -> int | None:
        """Point descriptor 2 at /dev/null; its old target's duplicate, or None when there is no real one."""
        try:
            if sys.stderr.fileno() != 2:
                return None
            sys.stderr.flush()
            saved = os.dup(2)
        except (AttributeError, OSError, ValueError):   # no real descriptor (captured): nothing to hide
            return None
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
        return saved


_quiet_stderr = _QuietStderr()


def _pillow_decode(data: bytes) -> np.ndarray | None:
    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(io.BytesIO(data)) as im:
                return np.asarray(im.convert("RGB"))
    except Exception:  # noqa: BLE001 - not an image Pillow can decode either
        return None


def _check_size(path: str, w: int, h: int, max_pixels: int) -> None:
    if w < 1 or h < 1:
        raise ValueError(f"{path}: an empty image ({w} x {h} pixels)")
    if w * h > max_pixels:
        raise ValueError(f"{path}: {w} x {h} = {w * h / 1e6:.0f} megapixels, over the limit of "
                         f"{max_pixels / 1e6:.0f} megapixels for one image")


def decode_image(data: bytes, path: str, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Decode ``data`` (the bytes of the file ``path``) to RGB uint8 of shape (H, W, 3).

    16-bit and float images are brought to 8 bits, grey and palette images to RGB; an alpha
    channel is dropped.

    Raises
    ------
    ValueError
        Naming ``path``: not an image, empty, or more than ``max_pixels`` pixels.
    """
    size = header_size(data)
    if size is not None:
        _check_size(path, *size, max_pixels)
    img = None
    if data:
        try:
            with _quiet_stderr():   # libpng and OpenCV print their own lines on a broken file
                img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        except cv2.error:
            img = None
    if img is not None:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB, dst=img)   # in place: one copy of a large scan, not two
    elif size is not None:
        img = _pillow_decode(data)
    if img is None:
        raise ValueError(f"{path}: not a readable image")
    _check_size(path, img.shape[1], img.shape[0], max_pixels)
    return img


def read_image(path: str, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """An RGB uint8 image; ValueError naming the file when it cannot be read or decoded.

    Parameters
    ----------
    path : str
    max_pixels : int
        Larger images are refused from their header, before they are decoded.

    Returns
    -------
    ndarray (h, w, 3) uint8
        RGB.
    """
    return decode_image(read_bytes(path), path, max_pixels)


def fit_within(rgb: np.ndarray, max_side: int) -> tuple[np.ndarray, float]:
    """A copy of ``rgb`` shrunk (area interpolation) so that its longer side is at most ``max_side`` px; the scale."""
    scale = min(1.0, max_side / max(rgb.shape[:2]))
    img = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale < 1 else rgb.copy()
    return img, scale


def image_digest(rgb: np.ndarray) -> str:
    """A digest of the decoded pixels: the same scan given twice (under two names, or re-saved) has the same one."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray(rgb.shape, np.int64).tobytes())
    h.update(np.ascontiguousarray(rgb).data)
    return h.hexdigest()
