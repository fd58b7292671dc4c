"""Vision (Burdea & Wolfson, II-B 1-6): segment, contour, smooth, breakpoints, sides."""

from .contour import piece_boundary, resample_closed, resample_open, signed_area
from .corners import Breakpoints, CornerConfig, find_breakpoints
from .cut_edge import CutEdgeConfig, with_cut_edges
from .pipeline import (IMAGE_SUFFIXES, Blob, VisionConfig, VisionResult, collect_inputs, draw_overlay,
                       extract_pieces, image_blobs, piece_from_blob, read_image)
from .segment import SegmentConfig, estimate_background, segment
from .shadow import ShadowConfig, shadow_vector, without_shadow
from .sides import SideConfig, classify_side, front_view_sides, split_sides
from .smooth import gaussian_smooth, shortest_path_in_strip

__all__ = ["piece_boundary", "resample_closed", "resample_open", "signed_area", "Breakpoints", "CornerConfig",
           "find_breakpoints", "IMAGE_SUFFIXES", "Blob", "VisionConfig", "VisionResult", "collect_inputs",
           "draw_overlay", "extract_pieces", "image_blobs", "piece_from_blob", "read_image", "SegmentConfig",
           "estimate_background", "segment", "SideConfig", "classify_side", "front_view_sides", "split_sides",
           "gaussian_smooth", "shortest_path_in_strip", "ShadowConfig", "shadow_vector", "without_shadow",
           "CutEdgeConfig", "with_cut_edges"]
