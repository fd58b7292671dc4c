"""One check for the configuration dataclasses: every number finite and in range, refused by name otherwise."""

from __future__ import annotations

import dataclasses
import math
import numbers


def check_numbers(config, at_least_one: tuple[str, ...] = (), positive: tuple[str, ...] = (),
                  whole: tuple[str, ...] = ()) -> None:
    """Check a configuration dataclass's numeric fields (those whose default is a number): a finite number,
    not negative; those named in ``at_least_one`` whole numbers of 1 or more, in ``whole`` whole numbers, in
    ``positive`` over 0.

    Raises
    ------
    ValueError
        Naming the class, the field and the value, e.g. ``BeamConfig.kbest must be ... got 0``.
    """
    name = type(config).__name__
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        numeric_default = isinstance(f.default, (int, float)) and not isinstance(f.default, bool)
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            if numeric_default:
                raise ValueError(f"{name}.{f.name} must be a number, got {v!r}")
            continue
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"{name}.{f.name} must be a finite number of at least 0, got {v!r}")
        if f.name in at_least_one and not (isinstance(v, int) and v >= 1):
            raise ValueError(f"{name}.{f.name} must be a whole number of at least 1, got {v!r}")
        if f.name in whole and not isinstance(v, int):
            raise ValueError(f"{name}.{f.name} must be a whole number of at least 0, got {v!r}")
        if f.name in positive and not float(v) > 0:
            raise ValueError(f"{name}.{f.name} must be over 0, got {v!r}")
