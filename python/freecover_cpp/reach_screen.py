"""A cheap screen before a placement candidate's full plan: inverse kinematics at a sample of the cells.

Stage B needs a configuration at every uv cell; a placement where one cell has none cannot plan. The
uv grid lives in the part's own frame and does not change with the placement, so it is built once per
search and each candidate only moves it. For a candidate, the cells farthest from and nearest to the
arm's first joint, and a sub-lattice of the rest, get an IK aiming the tool at the cell centre at the
standoff, tilted within alpha (plus how much the normal turns to the neighbouring cells): outward from where the start configuration aims (as Stage B grows),
seeded from the nearest cells solved before, then from the seeds Stage B's rescue uses (the start
posture turned toward the cell, and one joint at a time spread from it). The first cell no seed
reaches rejects the candidate. The screen is laxer than Stage B everywhere it can be (the whole
joint range, the whole cone alpha, no ray cast, no collisions), but its IK is seeded, so it proves
nothing: the tests compare it with the full plan on candidates that plan and candidates that do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from . import _core

EXTREMES = 8  # cells always in the sample: this many farthest from the first joint, and as many nearest
LATTICE = 48  # about this many cells of an even sub-lattice of the grid after them
NEIGHBOUR_SEEDS = 2  # the solutions of this many nearest cells solved before seed a cell first
SEED_SPREAD = 0.6  # rad: how far a spread seed moves one joint from the start posture (Stage B's rescue)
SPREAD_JOINTS = 5  # joints 2..6 get spread seeds
SETTINGS = {"extremes": EXTREMES, "lattice": LATTICE, "neighbour_seeds": NEIGHBOUR_SEEDS, "seed_spread": SEED_SPREAD,
            "spread_joints": SPREAD_JOINTS}


@dataclass(frozen=True)
class ReachScreen:
    """The sample's raw material: every cell of the job's uv grid in the mesh frame (m), the normals on
    the mesh's winding side; picklable, so it travels with a search to a Ray worker."""

    points: np.ndarray  # (n, 3) cell centres, mesh frame
    normals: np.ndarray  # (n, 3) unit, the winding side, mesh frame: the normal Stage B measures alpha against
    lattice: np.ndarray  # indices of the sub-lattice cells
    # rad, per cell: how far the normal turns to a neighbouring cell's. Stage B may aim anywhere inside a
    # cell (up to 0.4 of it off the centre), where the normal differs: the screen's cone is wider by this.
    slack: np.ndarray

    @classmethod
    def build(cls, mesh, config: "_core.PlannerConfig") -> "ReachScreen":
        """The grid of config's surface type, S_f and cell size on `mesh` (metres, mesh frame)."""
        grid = _core.build_uv_grid(mesh, config.surface_type, frame=config.surface_frame,
                                   cell=(config.du, config.dv), normal_sign=1)
        jk = np.asarray(grid.jk)
        stride = max(1, math.ceil(math.sqrt(len(jk) / LATTICE)))
        lattice = np.flatnonzero((jk[:, 0] % stride == 0) & (jk[:, 1] % stride == 0))
        points = np.asarray(grid.points, dtype=float)
        normals = interpolated_normals(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces), points,
                                       np.asarray(grid.faces))
        slack = np.zeros(len(points))
        for i in range(len(points)):
            for j in grid.neighbours(i):
                slack[i] = max(slack[i], math.acos(min(1.0, float(normals[i] @ normals[j]))))
        return cls(points, normals, lattice, slack)

    def check(self, config: "_core.PlannerConfig", vertices: np.ndarray, faces: np.ndarray) -> Optional[str]:
        """None when every sampled cell has a configuration at the placement config.mesh_pose, else why
        not (the first cell that has none, in the base frame)."""
        robot = config.robot
        pose = np.asarray(config.mesh_pose)
        sign = tool_side_sign(config, vertices @ pose[:3, :3].T + pose[:3, 3], faces)
        points = self.points @ pose[:3, :3].T + pose[:3, 3]
        normals = sign * self.normals @ pose[:3, :3].T
        centre = np.asarray(robot.joint_frames(np.zeros(robot.dof))[0])[:3, 3]
        aim_tool = np.asarray(config.tool) @ _translation_z(config.task.offset)
        start = np.asarray(config.start, dtype=float)
        aimed = (np.asarray(robot.fk(start)) @ aim_tool)[:3, 3]
        solved: List[int] = []
        solutions: List[np.ndarray] = []
        for cell in self.order(points - centre, points - aimed):
            near = np.argsort(np.linalg.norm(points[solved] - points[cell], axis=1), kind="stable")[:NEIGHBOUR_SEEDS]
            seeds = [solutions[i] for i in near] + spread_seeds(robot, start, points[cell])
            target = _aim(points[cell], normals[cell])
            cone = min(config.task.max_angle + self.slack[cell], 0.5 * math.pi - 1e-3)
            for seed in seeds:
                result = robot.ik(target, seed, mode="tool_z_cone", cone_angle=cone, tool=aim_tool)
                if result.success:
                    solved.append(cell)
                    solutions.append(np.asarray(result.q))
                    break
            else:
                x, y, z = points[cell]
                return (f"no configuration aims the tool at the cell at ({x:.3f}, {y:.3f}, {z:.3f}) m within "
                        f"max_angle from {len(seeds)} seeds")
        return None

    def order(self, from_centre: np.ndarray, from_aimed: np.ndarray) -> List[int]:
        """The cells to check, in order of distance from where the start configuration aims the tool (as
        Stage B grows from there, each seeded from the nearest cells solved before it): the sample's
        EXTREMES farthest from and nearest to the first joint, and the sub-lattice."""
        by_distance = np.argsort(-np.linalg.norm(from_centre, axis=1), kind="stable")
        sample = np.unique(np.concatenate([by_distance[:EXTREMES], by_distance[::-1][:EXTREMES], self.lattice]))
        return [int(c) for c in sample[np.argsort(np.linalg.norm(from_aimed[sample], axis=1), kind="stable")]]


def spread_seeds(robot, start: np.ndarray, point: np.ndarray) -> List[np.ndarray]:
    """The start posture with the base joint turned toward `point` (base frame), then that posture with
    one joint at a time (joints 2..6) moved by +-SEED_SPREAD, clamped to the limits."""
    lower, upper = np.asarray(robot.limits.lower), np.asarray(robot.limits.upper)
    turned = start.copy()
    turned[0] = np.clip(math.atan2(point[1], point[0]), lower[0], upper[0])
    seeds = [turned]
    for j in range(1, min(SPREAD_JOINTS, robot.dof - 1) + 1):
        for sign in (-1.0, 1.0):
            s = turned.copy()
            s[j] = np.clip(s[j] + sign * SEED_SPREAD, lower[j], upper[j])
            seeds.append(s)
    return seeds


def interpolated_normals(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, on: np.ndarray) -> np.ndarray:
    """The surface normal at each point (on face on[i]) as MeshIndex.surface_normal gives it: the
    area-weighted vertex normals interpolated barycentrically, the face's own where they cancel."""
    corners = vertices[faces]
    doubled = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    vertex = np.zeros_like(vertices)
    for c in range(3):
        np.add.at(vertex, faces[:, c], 0.5 * doubled)
    vertex /= np.maximum(np.linalg.norm(vertex, axis=1, keepdims=True), 1e-300)
    a, b, c = (corners[on, i] for i in range(3))
    n = doubled[on]
    area2 = np.einsum("ij,ij->i", n, n)
    w1 = np.einsum("ij,ij->i", np.cross(points - a, c - a), n) / area2
    w2 = np.einsum("ij,ij->i", np.cross(b - a, points - a), n) / area2
    weights = np.stack([1.0 - w1 - w2, w1, w2], axis=1)
    out = np.einsum("ik,ikj->ij", weights, vertex[faces[on]])
    length = np.linalg.norm(out, axis=1, keepdims=True)
    own = n / np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 1e-6, out / np.maximum(length, 1e-300), own)


def tool_side_sign(config: "_core.PlannerConfig", world_vertices: np.ndarray, faces: np.ndarray) -> int:
    """The planner's normal sign: +1 (the winding side) or -1; for tool_side auto the side that faces
    the TCP of the start configuration, area-weighted over the faces (as planner.cpp decides it)."""
    if config.tool_side == "normals":
        return 1
    if config.tool_side == "flip":
        return -1
    viewpoint = (np.asarray(config.robot.fk(config.start)) @ np.asarray(config.tool))[:3, 3]
    corners = world_vertices[faces]
    doubled_area = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    toward = viewpoint - corners.mean(axis=1)
    length = np.linalg.norm(toward, axis=1, keepdims=True)
    toward = np.divide(toward, length, out=np.zeros_like(toward), where=length > 0)
    return 1 if 0.5 * float(np.einsum("ij,ij->", doubled_area, toward)) >= 0.0 else -1


def _translation_z(d: float) -> np.ndarray:
    t = np.eye(4)
    t[2, 3] = d
    return t


def _aim(point: Sequence[float], normal: Sequence[float]) -> np.ndarray:
    """A target whose z axis points along -normal onto `point` (its roll does not matter to the IK)."""
    z = -np.asarray(normal, dtype=float)
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    target = np.eye(4)
    target[:3, 0], target[:3, 1], target[:3, 2], target[:3, 3] = x, np.cross(z, x), z, point
    return target
