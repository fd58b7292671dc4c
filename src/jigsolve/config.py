"""One check for the configuration dataclasses: every number finite and in range, refused by name otherwise."""

from __future__ import annotations

import dataclasses
import math


def check_numbers(config, at_least_one: tuple[str, ...] = (), positive: tuple[str, ...] = ()) -> None:
    """Check a configuration dataclass's numeric fields: finite and not negative; those named in
    ``at_least_one`` whole numbers of 1 or more, those in ``positive`` over 0.

    Raises
    ------
    ValueError
        Naming the class, the field and the value, e.g. ``BeamConfig.kbest must be ... got 0``.
    """
    name = type(config).__name__
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"{name}.{f.name} must be a finite number of at least 0, got {v!r}")
        if f.name in at_least_one and not (isinstance(v, int) and v >= 1):
            raise ValueError(f"{name}.{f.name} must be a whole number of at least 1, got {v!r}")
        if f.name in positive and not v > 0:
            raise ValueError(f"{name}.{f.name} must be over 0, got {v!r}")
