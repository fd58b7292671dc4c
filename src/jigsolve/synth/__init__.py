"""Synthetic cut puzzles and simulated scans with ground truth (the test bench)."""

from .cut import Cut, CutConfig
from .generate import SVG_NAME, TRUTH_NAME, SynthConfig, SynthSet, cut_svg, describe, make_synth
from .scan import BACKGROUNDS, PICTURES, ScanConfig

__all__ = ["Cut", "CutConfig", "ScanConfig", "SynthConfig", "SynthSet", "make_synth", "describe", "cut_svg",
           "TRUTH_NAME", "SVG_NAME", "BACKGROUNDS", "PICTURES"]
