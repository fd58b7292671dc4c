"""Shared fixtures: the real scans beside the project, small synthetic sets."""

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real scans folder ``../shared/data``; fails (not skips) with a clear message when missing."""
    if not DATA.is_dir():
        pytest.fail(f"real scans folder {DATA} is missing: tests read the real data from ../shared/data beside the "
                    "project's root")
    return DATA


@pytest.fixture(scope="session")
def small_synth():
    """A 4 x 5 puzzle at 120 px, 10 pieces a sheet, default noise."""
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    return make_synth(SynthConfig(cut=CutConfig(rows=4, cols=5), scan=ScanConfig(px=120, per_sheet=10), seed=7))
