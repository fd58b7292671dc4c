"""Force traces of a mating, drawn like the paper's Fig. 13 (force against time), with OpenCV."""

from __future__ import annotations

import cv2
import numpy as np

_COLOURS = [(200, 80, 30), (40, 40, 200), (40, 150, 40), (160, 60, 160)]  # BGR


def plot_traces(trace: dict, channels: list[tuple[str, str]] | None = None, width: int = 900,
                panel_height: int = 220, title: str = "") -> np.ndarray:
    """One panel per channel of ``trace`` (``"t"`` in s against each named series), a white BGR image.

    ``channels`` lists (key, label); by default the vertical finger force, the
    force along P1G1 and the z encoder.
    """
    channels = channels or [("fz_n", "finger force, vertical (N)"), ("fu_n", "finger force along P1G1 (N)"),
                            ("z_enc_mm", "z encoder (mm)")]
    t = np.asarray(trace["t"], float)
    if len(t) < 2:
        raise ValueError("the trace holds fewer than two samples")
    top, left, right, bottom = 34 if title else 12, 70, 16, 30
    img = np.full((top + len(channels) * panel_height + bottom, width, 3), 255, np.uint8)
    if title:
        cv2.putText(img, title, (left, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    x0, x1 = left, width - right
    tx = x0 + (t - t[0]) / max(t[-1] - t[0], 1e-12) * (x1 - x0)
    for k, (key, label) in enumerate(channels):
        y = np.asarray(trace[key], float)
        ya, yb = top + k * panel_height + 18, top + (k + 1) * panel_height - 12
        lo, hi = float(y.min()), float(y.max())
        if hi - lo < 1e-9:
            lo, hi = lo - 1, hi + 1
        pad = 0.08 * (hi - lo)
        lo, hi = lo - pad, hi + pad
        ty = yb - (y - lo) / (hi - lo) * (yb - ya)
        cv2.rectangle(img, (x0, ya), (x1, yb), (180, 180, 180), 1)
        if lo < 0 < hi:
            zy = int(round(yb - (0 - lo) / (hi - lo) * (yb - ya)))
            cv2.line(img, (x0, zy), (x1, zy), (210, 210, 210), 1)
        pts = np.stack([tx, ty], axis=1).round().astype(np.int32)
        cv2.polylines(img, [pts], False, _COLOURS[k % len(_COLOURS)], 1, cv2.LINE_AA)
        cv2.putText(img, label, (x0 + 6, ya + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        for v, yy in ((hi - pad, ya + 10), (lo + pad, yb)):
            cv2.putText(img, f"{v:.2f}", (4, int(yy)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (60, 60, 60), 1, cv2.LINE_AA)
    cv2.putText(img, f"time (s): {t[0]:.2f} to {t[-1]:.2f}", (x0, img.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX,
                0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return img
