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


@pytest.fixture
def similar_pictured(tmp_path):
    """A function (rows, cols, seed, background) -> (synth, pieces): a ``--similar`` astronaut puzzle as
    ``benchmarks/solve.py --part picture`` generates it (150 px, 30 pieces a sheet), written into ``tmp_path``,
    and the pieces vision finds in it."""
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
    from jigsolve.vision import collect_inputs, extract_pieces

    def make(rows: int, cols: int, seed: int, background: str):
        synth = make_synth(SynthConfig(cut=CutConfig(rows, cols, similar=True), seed=seed,
                                       scan=ScanConfig(px=150, per_sheet=30, picture="astronaut",
                                                       background=background)))
        synth.write(tmp_path, workers=2)
        return synth, list(extract_pieces(collect_inputs([str(tmp_path)])[0], workers=2).solution.pieces)
    return make
