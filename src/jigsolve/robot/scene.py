"""MuJoCo scene from piece outlines (Burdea & Wolfson, III-A).

Each piece outline (mm) becomes a thin wooden prism.  MuJoCo collides convex
shapes only, so a non-convex outline is split exactly into convex parts: a
constrained Delaunay triangulation (shapely), whose neighbouring parts are
merged while their union stays convex (Hertel-Mehlhorn).  Each part is a
prism mesh, which MuJoCo's convex hull reproduces exactly.

The fixed piece P1 lies free on the table, held by a magnet-like force (the
paper's electromagnet, about 4 N).  The moving piece P2 hangs from a Cartesian
robot (x, y, z slides, a pitch and a yaw hinge, like the IBM 7565) whose
servos are compliant: position actuators with damping, an
impedance.  A force-torque sensor at the gripper is the robot's only sense of
the world, beside its own joint encoders.
"""

from __future__ import annotations

from typing import Any

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from ..config import check_numbers


@dataclass(frozen=True)
class SceneConfig:
    """Physical parameters; lengths in mm, masses from density in kg/m^3, forces in N."""

    thickness_mm: float = 3.0
    density: float = 700.0          # wood
    friction: float = 0.4
    clearance_mm: float = 0.3       # gap between the mating sides
    magnet_n: float = 4.0           # force holding P1 on the table (III-A)
    timestep: float = 0.0005        # s; chosen by tests/robot: penetration far below the clearance
    kp_xy: float = 400.0            # N/m: compliant in the plane
    kp_z: float = 400.0
    kp_yaw: float = 2.0             # N m / rad
    kp_pitch: float = 2.0           # N m / rad
    damping_ratio: float = 1.0
    simplify_mm: float = 0.05       # outline simplification before the convex partition
    reach_mm: float = 150.0         # work envelope: x and y within this of the fixed piece's centre

    def __post_init__(self) -> None:
        check_numbers(self, positive=("thickness_mm",))


def check_outline(outline: np.ndarray, name: str = "outline") -> Polygon:
    """The outline as a valid polygon; ValueError naming it when it self-intersects or is degenerate."""
    p = np.asarray(outline, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3 or not np.isfinite(p).all():
        raise ValueError(f"{name}: need an (n, 2) finite outline with n >= 3, got shape {p.shape}")
    poly = Polygon(p)
    if not poly.is_valid:
        raise ValueError(f"{name}: the outline intersects itself ({shapely.is_valid_reason(poly)})")
    if poly.area <= 0:
        raise ValueError(f"{name}: the outline encloses no area")
    return poly


def _is_convex(poly: Polygon, tol: float = 1e-9) -> bool:
    return poly.convex_hull.area - poly.area <= tol * max(poly.area, 1.0)


def convex_parts(poly: Polygon) -> list[Polygon]:
    """Exact partition of a simple polygon into convex polygons (triangulate, then merge while convex)."""
    tris = [t for t in shapely.constrained_delaunay_triangles(poly).geoms if t.area > 0]
    parts = list(tris)
    merged = True
    while merged:
        merged = False
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                a, b = parts[i], parts[j]
                if a.intersection(b).length <= 0:   # share an edge, not just a vertex
                    continue
                u = shapely.union(a, b)
                if u.geom_type == "Polygon" and _is_convex(u):
                    parts[i] = shapely.normalize(u.simplify(0))
                    del parts[j]
                    merged = True
                    break
            if merged:
                break
    return parts


def prism_vertices(part: Polygon, thickness: float) -> np.ndarray:
    """Vertices (k, 3) of a convex part extruded from z = 0 to ``thickness`` (same units)."""
    xy = np.asarray(part.exterior.coords)[:-1]
    return np.vstack([np.c_[xy, np.zeros(len(xy))], np.c_[xy, np.full(len(xy), thickness)]])


def prism_mesh_assets(name: str, parts: list[Polygon], t_m: float) -> tuple[str, list[str]]:
    """MJCF <mesh> assets, one prism of thickness ``t_m`` (m) per convex part, and their names."""
    assets, names = [], []
    for k, part in enumerate(parts):
        v = prism_vertices(part, t_m)
        n = f"{name}_{k}"
        assets.append(f'<mesh name="{n}" vertex="{" ".join(f"{x:.7f}" for x in v.ravel())}"/>')
        names.append(n)
    return "\n".join(assets), names


def piece_parts_m(outline_mm: np.ndarray, cfg: SceneConfig, name: str, shrink_mm: float) -> list[Polygon]:
    """Convex parts (in metres, about the outline's centroid) of an outline shrunk by ``shrink_mm``."""
    poly = check_outline(outline_mm, name)
    poly = poly.buffer(-shrink_mm, join_style="mitre").simplify(cfg.simplify_mm)
    if poly.geom_type != "Polygon" or poly.is_empty:
        raise ValueError(f"{name}: the outline vanishes when shrunk by the clearance")
    return convex_parts(shapely.affinity.scale(poly, 1e-3, 1e-3, origin=(0, 0)))


# Links of the Cartesian robot are light; the servo sees the piece's mass (and the links').
LINK_MASS, LINK_INERTIA = 0.02, 1e-6
WRIST_MASS = 1e-4   # the pitch link: light, so that adding it leaves the servos' loads as they were


def _robot_xml(cfg: SceneConfig, c2: np.ndarray, g2: str, mz: float, t: float,
               pitch_axis: tuple[float, float]) -> str:
    """The Cartesian robot (x, y, z slides, pitch and yaw hinges) holding P2 (geoms ``g2``) at ``c2``."""
    link_mass, inertia, wrist_mass = LINK_MASS, LINK_INERTIA, WRIST_MASS

    def damp(kp, mass):
        return 2 * cfg.damping_ratio * np.sqrt(kp * mass)

    return f"""    <body name="rx" pos="{c2[0]} {c2[1]} 0">
      <joint name="x" type="slide" axis="1 0 0" damping="{damp(cfg.kp_xy, mz + 2 * link_mass):.5f}"/>
      <inertial pos="0 0 0" mass="{link_mass}" diaginertia="{inertia} {inertia} {inertia}"/>
      <body name="ry"><joint name="y" type="slide" axis="0 1 0" damping="{damp(cfg.kp_xy, mz + link_mass):.5f}"/>
        <inertial pos="0 0 0" mass="{link_mass}" diaginertia="{inertia} {inertia} {inertia}"/>
        <body name="rz"><joint name="z" type="slide" axis="0 0 1" damping="{damp(cfg.kp_z, mz):.5f}"/>
          <inertial pos="0 0 0" mass="{link_mass}" diaginertia="{inertia} {inertia} {inertia}"/>
          <body name="wrist"><joint name="pitch" type="hinge" axis="{pitch_axis[0]} {pitch_axis[1]} 0"
              damping="{damp(cfg.kp_pitch, 1e-5):.6f}"/>
            <inertial pos="0 0 0" mass="{wrist_mass}" diaginertia="{inertia} {inertia} {inertia}"/>
            <body name="p2"><joint name="yaw" type="hinge" axis="0 0 1" damping="{damp(cfg.kp_yaw, 1e-5):.6f}"/>
              <site name="gripper" pos="0 0 {t}"/>
              {g2}
            </body>
          </body>
        </body>
      </body>
    </body>"""


def pair_scene_xml(fixed_mm: np.ndarray | list[np.ndarray], moving_mm: np.ndarray, cfg: SceneConfig = SceneConfig(),
                   pitch_axis: tuple[float, float] = (0.0, 1.0)) -> tuple[str, np.ndarray]:
    """MJCF of the fixed piece(s) (``fixed_mm``, one outline or a list, world frame) and the moving piece P2
    (``moving_mm``, world frame, held by the robot at its centroid).

    Returns the XML and P2's centroid (m), the gripper's origin.  Each outline
    is shrunk by half the clearance, so mating sides leave ``clearance_mm``
    between them.  Fixed bodies are named p1, p1_1, p1_2, ...  The wrist's
    pitch axis is horizontal along ``pitch_axis`` (table axes), through P2's
    centroid on its underside.
    """
    t = cfg.thickness_mm * 1e-3
    fixed_list: list[Any] = [fixed_mm] if np.asarray(fixed_mm[0]).ndim == 1 else list(fixed_mm)
    if cfg.reach_mm < 1.5 * cfg.thickness_mm:
        raise ValueError(f"work envelope {cfg.reach_mm} mm is too small")
    fixed_parts = [piece_parts_m(f, cfg, "fixed piece" if k == 0 else f"fixed piece {k + 1}", cfg.clearance_mm / 2)
                   for k, f in enumerate(fixed_list)]
    p2 = piece_parts_m(moving_mm, cfg, "moving piece", cfg.clearance_mm / 2)
    c2 = np.asarray(shapely.union_all(p2).centroid.coords[0])
    p2 = [shapely.affinity.translate(p, -c2[0], -c2[1]) for p in p2]
    assets, bodies = [], []
    for k, parts in enumerate(fixed_parts):
        name = "p1" if k == 0 else f"p1_{k}"
        a_k, n_k = prism_mesh_assets(name, parts, t)
        assets.append(a_k)
        geoms = "".join(f'<geom type="mesh" mesh="{n}" density="{cfg.density}"/>' for n in n_k)
        bodies.append(f'<body name="{name}" pos="0 0 0"><freejoint name="{name}"/>{geoms}</body>')
    a2, n2 = prism_mesh_assets("p2", p2, t)
    m2 = cfg.density * t * sum(p.area for p in p2)   # kg

    g2 = "\n".join(f'<geom type="mesh" mesh="{n}" density="{cfg.density}"/>' for n in n2)
    mz = m2 + LINK_MASS
    robot = _robot_xml(cfg, c2, g2, mz, t, pitch_axis)
    fixed_bodies = "\n    ".join(bodies)
    fixed_assets = "\n".join(assets)
    xml = f"""<mujoco model="jigsolve mating">
  <option timestep="{cfg.timestep}" gravity="0 0 -9.81" cone="elliptic" impratio="5"/>
  <default><geom friction="{cfg.friction} 0.005 0.0001" condim="4" solref="0.002 1"
                 solimp="0.95 0.99 0.0005"/></default>
  <asset>{fixed_assets}
{a2}</asset>
  <worldbody>
    <geom name="table" type="plane" size="0.4 0.4 0.01" pos="0 0 0"/>
    {fixed_bodies}
{robot}
  </worldbody>
  <actuator>
    <position name="x" joint="x" kp="{cfg.kp_xy}"/>
    <position name="y" joint="y" kp="{cfg.kp_xy}"/>
    <position name="z" joint="z" kp="{cfg.kp_z}"/>
    <position name="yaw" joint="yaw" kp="{cfg.kp_yaw}"/>
    <position name="pitch" joint="pitch" kp="{cfg.kp_pitch}"/>
  </actuator>
  <sensor>
    <force name="finger_force" site="gripper"/>
    <torque name="finger_torque" site="gripper"/>
    <jointpos name="enc_x" joint="x"/><jointpos name="enc_y" joint="y"/>
    <jointpos name="enc_z" joint="z"/><jointpos name="enc_yaw" joint="yaw"/>
    <jointpos name="enc_pitch" joint="pitch"/>
  </sensor>
</mujoco>"""
    return xml, c2
