"""Global assembly (Burdea & Wolfson, II-C): frame (ATSP), interior (beam), pose, render; without a frame,
clusters grown from the surest matings."""

from .clusters import ClusterConfig, grow_clusters
from .frame import Frame, FrameConfig, assemble_frame, solve_atsp_exact, solve_atsp_heuristic
from .interior import BeamConfig, fill_interior
from .mixed import MixedConfig, PuzzleCountError, frame_cover
from .render import draw_assembly_map, render_assembled, render_clusters
from .solve import Assembly, AssemblyConfig, assemble

__all__ = ["Frame", "FrameConfig", "assemble_frame", "solve_atsp_exact", "solve_atsp_heuristic", "BeamConfig",
           "fill_interior", "draw_assembly_map", "render_assembled", "render_clusters", "Assembly", "AssemblyConfig",
           "assemble", "ClusterConfig", "grow_clusters", "MixedConfig", "PuzzleCountError", "frame_cover"]
