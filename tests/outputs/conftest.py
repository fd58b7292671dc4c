"""A small solved puzzle with every output written, for the tests of the pages."""

import pytest


@pytest.fixture(scope="session")
def solved(tmp_path_factory):
    """A generated 3 x 4 puzzle solved with every output written."""
    from jigsolve import api
    from jigsolve.outputs import save_solve
    from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth

    root = tmp_path_factory.mktemp("guide")
    make_synth(SynthConfig(cut=CutConfig(rows=3, cols=4), scan=ScanConfig(px=120, per_sheet=6), seed=3)).write(
        root / "scans")
    result = api.solve([str(root / "scans")])
    save_solve(result, root / "solved")
    return result, root / "solved"
