"""Local matching (Burdea & Wolfson, II-B 7): side-pair scores, pre-filters, candidate structure."""

from .candidates import Candidates, MatchConfig, SideTable, all_pairs, candidates_to_dict
from .picture import PictureConfig
from .prefilter import PrefilterConfig, compatible, side_descriptors
from .score import PairScore, procrustes_2d, side_score

__all__ = ["Candidates", "MatchConfig", "PictureConfig", "SideTable", "all_pairs", "candidates_to_dict",
           "PrefilterConfig", "compatible",
           "side_descriptors", "PairScore", "procrustes_2d", "side_score"]
