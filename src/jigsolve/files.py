"""Files written whole or not at all, for any name the file system allows.

Every output of jigsolve goes through here: a file is written under a
temporary name in its own folder and renamed over the target, so an
interrupted run never leaves a half-written file that a later command
reads as good; a folder of results is built in a staging folder and moved
in only when complete (:func:`staged_folder`).  Images are encoded in
memory and written by Python, never through OpenCV's path handling, which
fails on names that are not valid UTF-8.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

__all__ = ["OutputError", "write_bytes_atomic", "write_text_atomic", "encode_image", "write_image",
           "safe_stem", "is_staging", "staged_folder"]

STAGING_PREFIX = ".jigsolve-partial-"
IMAGE_ENCODINGS = {".png": ".png", ".jpg": ".jpg", ".jpeg": ".jpg", ".tif": ".tiff", ".tiff": ".tiff",
                   ".bmp": ".bmp"}
MAX_STEM_CHARS = 60   # output names made from an input's name stay far below the file system's 255 bytes


class OutputError(Exception):
    """An output could not be written: the message names the path and the cause."""


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Parameters
    ----------
    path : str or Path
    data : bytes

    Raises
    ------
    OutputError
        Naming ``path`` and the system's reason (read-only folder, full disk...).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name[:100]}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:   # Ctrl-C too: no temporary file is left behind
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, OSError):
            raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` as UTF-8 (unencodable characters escaped) to ``path``, whole or not at all.

    Parameters
    ----------
    path : str or Path
    text : str

    Raises
    ------
    OutputError
    """
    write_bytes_atomic(path, text.encode("utf-8", errors="backslashreplace"))


def encode_image(rgb: np.ndarray, suffix: str, jpeg_quality: int = 92) -> bytes:
    """An RGB (or grey) uint8 array encoded in the format named by ``suffix`` ('.png', '.jpg'...).

    Parameters
    ----------
    rgb : ndarray (h, w, 3) or (h, w), uint8
    suffix : str
        '.png', '.jpg', '.jpeg', '.tif', '.tiff' or '.bmp'.
    jpeg_quality : int

    Returns
    -------
    bytes

    Raises
    ------
    OutputError
        An unknown suffix, or an image OpenCV cannot encode.
    """
    import cv2

    ext = IMAGE_ENCODINGS.get(suffix.lower())
    if ext is None:
        raise OutputError(f"cannot write images as {suffix!r}: use one of {', '.join(sorted(IMAGE_ENCODINGS))}")
    img = rgb[..., ::-1] if rgb.ndim == 3 else rgb
    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if ext == ".jpg" else []
    ok, buf = cv2.imencode(ext, np.ascontiguousarray(img), params)
    if not ok:
        raise OutputError(f"cannot encode a {rgb.shape[1]} x {rgb.shape[0]} image as {ext}")
    return buf.tobytes()


def write_image(path: str | Path, rgb: np.ndarray) -> None:
    """Write an RGB uint8 image to ``path`` (format from the suffix), whole or not at all.

    Parameters
    ----------
    path : str or Path
        Any name the file system allows; the suffix names the format.
    rgb : ndarray (h, w, 3) uint8

    Raises
    ------
    OutputError
    """
    path = Path(path)
    write_bytes_atomic(path, encode_image(rgb, path.suffix))


def jpeg_data_url(rgb: np.ndarray, quality: int = 80) -> str:
    """An RGB image as a ``data:image/jpeg;base64,...`` URL, for pages that hold their pictures themselves
    (guide.html, report.html's thumbnails).

    Parameters
    ----------
    rgb : ndarray (h, w, 3) uint8
    quality : int
        JPEG quality, 1-100.

    Returns
    -------
    str
    """
    import base64

    return "data:image/jpeg;base64," + base64.b64encode(encode_image(rgb, ".jpg", quality)).decode("ascii")

def safe_stem(name: str, limit: int = MAX_STEM_CHARS) -> str:
    """A file-name stem made from an input's ``name``: word characters, dots and dashes.

    Parameters
    ----------
    name : str
        The input's file name or label (any characters).
    limit : int
        Longest stem kept, in characters.

    Returns
    -------
    str
        Never empty ("image" when nothing is left).
    """
    stem = re.sub(r"[^\w.-]+", "_", Path(name).stem).strip("._") or "image"
    return stem[:limit]


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_staging(folder: Path) -> None:
    """Remove staging folders that runs killed before they finished left in ``folder``."""
    if not folder.is_dir():
        return
    for p in folder.iterdir():
        if p.name.startswith(STAGING_PREFIX) and p.is_dir():
            pid = p.name[len(STAGING_PREFIX):]
            if not (pid.isdigit() and _pid_alive(int(pid)) and int(pid) != os.getpid()):
                shutil.rmtree(p, ignore_errors=True)


def is_staging(path: Path) -> bool:
    """True for a staging folder of an unfinished run (ours, never a user's file).

    Parameters
    ----------
    path : Path

    Returns
    -------
    bool
    """
    return path.name.startswith(STAGING_PREFIX)


@contextlib.contextmanager
def staged_folder(out: str | Path, is_ours: Callable[[Path], bool], keep: tuple[str, ...] = ()) -> Iterator[Path]:
    """Yield a staging folder inside ``out``; on success its files replace ``out``'s earlier outputs.

    The caller has checked that ``out`` holds nothing but earlier outputs
    (``is_ours``).  Earlier outputs (but those named in ``keep``, such as an
    input read from there) stay untouched until the new ones are all
    written; on any error or interruption the staging folder is removed, and
    ``out`` too when this call created it and it is still empty.

    Parameters
    ----------
    out : str or Path
        The output folder.
    is_ours : callable
        ``is_ours(path)``: True for an earlier output that the new ones replace.
    keep : tuple of str
        Names never removed.

    Yields
    ------
    Path
        The staging folder to write into.

    Raises
    ------
    OutputError
        When ``out`` cannot be created or written.
    """
    out = Path(out)
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(out)
        stage = out / f"{STAGING_PREFIX}{os.getpid()}"
        shutil.rmtree(stage, ignore_errors=True)
        stage.mkdir()
    except OSError as e:
        raise OutputError(f"cannot write to the output folder {out}: {e.strerror or e}") from None
    try:
        yield stage
        _commit(stage, out, lambda p: is_ours(p) and p.name not in keep)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()   # only succeeds when nothing landed


def _commit(stage: Path, out: Path, is_ours: Callable[[Path], bool]) -> None:
    """Move the staged files into ``out`` (each by an atomic rename), then drop earlier outputs not replaced."""
    new = sorted(p.name for p in stage.iterdir())
    try:
        for name in new:
            target = out / name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(stage / name, target)
        for p in out.iterdir():
            if p.name not in new and not is_staging(p) and is_ours(p):
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p)
                else:
                    p.unlink()
    except OSError as e:
        raise OutputError(f"cannot write to the output folder {out}: {e.strerror or e}") from None
