"""Poses of a corpus shape in the Panda's base frame (z up, the robot at the origin).

A placement turns the shape so that its working side faces a given way, then moves the centroid of
its vertices to a given point: everything in metres and degrees, the job's `mesh.pose`. The points
were chosen with the independent IK (independent.reach_cells, offset 0.10 m, the default tool 0.10
m along the flange z, alpha 10 deg) to lie inside what the arm reaches, the edge-of-reach ones
close to where it stops reaching.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np

from .shapes import Shape


@dataclass(frozen=True)
class Placement:
    """`facing`: world direction of the working side ("robot" = horizontal, toward the base);
    `up`: world direction of the shape's sweep/axis (projected off the facing); `yaw_deg`: a turn
    about the world z after that; `centre`: where the centroid goes (m)."""

    name: str
    facing: object  # "robot" or a 3-vector
    up: Tuple[float, float, float]
    centre: Tuple[float, float, float]
    yaw_deg: float = 0.0
    horizontal_facing: bool = False  # use only the horizontal part of the shape's facing (upright parts)


PLACEMENTS: Dict[str, Placement] = {
    # standing, the working side toward the robot: the tool roughly horizontal
    "upright": Placement("upright", "robot", (0, 0, 1), (0.60, 0.0, 0.42), horizontal_facing=True),
    # lying with the working side up: the tool pointing down, as in the ready pose
    "face_up": Placement("face_up", (0, 0, 1), (0, 1, 0), (0.50, 0.0, 0.12)),
    # face up, turned 135 deg about the vertical, off to the side
    "yawed": Placement("yawed", (0, 0, 1), (0, 1, 0), (0.45, 0.18, 0.14), yaw_deg=135.0),
    # face up, near the far edge of the reach
    "edge": Placement("edge", (0, 0, 1), (0, 1, 0), (0.66, 0.0, 0.10)),
    # standing, turned 35 deg to the side (tool horizontal, pointing out to the left)
    "upright_side": Placement("upright_side", "robot", (0, 0, 1), (0.45, 0.38, 0.40), horizontal_facing=True),
}


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation with columns (a, b', a x b'), b' = b made orthogonal to a."""
    a = _unit(a)
    b = _unit(b - (b @ a) * a)
    return np.column_stack([a, b, np.cross(a, b)])


def rpy_deg(r: np.ndarray) -> Tuple[float, float, float]:
    """URDF roll-pitch-yaw (deg) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = np.arcsin(-np.clip(r[2, 0], -1, 1))
    roll = np.arctan2(r[2, 1], r[2, 2])
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return tuple(float(np.degrees(x)) for x in (roll, pitch, yaw))


def rotation_from_rpy(rpy: Tuple[float, float, float]) -> np.ndarray:
    roll, pitch, yaw = np.radians(rpy)
    cx, sx, cy, sy, cz, sz = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def pose_of(shape: Shape, placement: Placement) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
    """(xyz m, rpy_deg) of the mesh frame in the base frame."""
    facing = shape.facing.copy()
    if placement.horizontal_facing:
        facing = facing - (facing @ shape.up) * shape.up
    centre = np.asarray(placement.centre, float)
    if isinstance(placement.facing, str):
        world_facing = _unit([-centre[0], -centre[1], 0.0])
    else:
        world_facing = _unit(placement.facing)
    world_up = np.asarray(placement.up, float)
    # R maps the shape's (facing, up) frame onto the world's (world_facing, world_up) frame.
    r = _frame(world_facing, world_up) @ _frame(facing, shape.up).T
    yaw = np.radians(placement.yaw_deg)
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    r = rz @ r
    rpy = rpy_deg(r)
    r = rotation_from_rpy(rpy)  # the rotation the job will apply, exactly
    xyz = centre - r @ shape.vertices.mean(axis=0)
    return tuple(float(x) for x in xyz), rpy


def world_vertices(shape: Shape, placement: Placement) -> np.ndarray:
    """The shape's vertices in the base frame under `placement` (m)."""
    xyz, rpy = pose_of(shape, placement)
    return shape.vertices @ rotation_from_rpy(rpy).T + np.asarray(xyz)
