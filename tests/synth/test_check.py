"""The simulated scans against real ones from ../shared/data, by the same measures."""

import cv2
import pytest

from jigsolve.synth import CutConfig, ScanConfig, SynthConfig, make_synth
from jigsolve.synth.check import edge_stats


@pytest.fixture(scope="module")
def simulated():
    synth = make_synth(SynthConfig(cut=CutConfig(3, 3), scan=ScanConfig(px=220, per_sheet=9), seed=4))
    return edge_stats(synth.render_sheet(0))


def test_edges_and_noise_look_like_a_real_scan(shared_data, simulated):
    real = edge_stats(cv2.imread(str(shared_data / "toystory-back-48" / "1.png"))[..., ::-1])
    # The same scanner-like edge: anti-aliasing plus blur, within 30 % of the real scan's width.
    assert real["edge_width_px"] == pytest.approx(simulated["edge_width_px"], rel=0.3)
    # Background noise of the same order (real: 2.6 grey levels).
    assert 0.5 < simulated["background_noise"] / real["background_noise"] < 2.0


def test_a_clean_render_has_sharper_edges_than_a_scan(simulated):
    clean = make_synth(SynthConfig(cut=CutConfig(3, 3), scan=ScanConfig(px=220, per_sheet=9, noise=0), seed=4))
    stats = edge_stats(clean.render_sheet(0))
    assert stats["edge_width_px"] < simulated["edge_width_px"]
    assert stats["background_noise"] < 0.5
