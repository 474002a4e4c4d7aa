"""The output directory of a run: report.json, the CSV tables and the two figures.

Everything is written into a hidden staging directory next to the target (same filesystem) and
renamed into place, so an interrupted or failed run leaves the old outputs or the complete new
ones, never a partial directory. Only what the run produced is written: a plan that failed at
feasibility has report.json, uv_grid.csv and uv_grid.png and nothing of the later stages.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import uuid
from pathlib import Path
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from . import _core

FLOAT_FORMAT = "%.9g"  # fixed, so identical runs write identical bytes
STAGES = ("feasibility", "pattern", "path", "collision")


class OutputExistsError(_core.InvalidInputError):
    """The output directory exists and replacing it was not asked for."""


def check_target(out_dir: os.PathLike, force: bool) -> Path:
    """The absolute output directory; OutputExistsError if it exists and force is False."""
    target = Path(out_dir).absolute()
    if target.exists() and not target.is_dir():
        raise OutputExistsError(f"{target}: exists and is not a directory")
    if target.exists() and not force:
        raise OutputExistsError(f"{target}: output directory exists; use --force to replace it")
    return target


def write_outputs(out_dir: os.PathLike, job, mesh, robot, result, force: bool = False, figures: bool = True,
                  config=None) -> Path:
    """Writes the outputs of `result` (an fc.PlanResult) for `job` into out_dir, atomically.
    `mesh` is the fc.Mesh planned on (mesh frame, m), `robot` the fc.RobotModel; `config`, the
    fc.PlannerConfig planned with, is saved as planner_config.txt (what a C++ cell controller loads).
    Returns out_dir."""
    target = check_target(out_dir, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = _sibling(target, "partial")
    staging.mkdir()  # unlike mkdtemp, mkdir honours the umask, so the outputs get the usual permissions
    try:
        write_files(staging, job, mesh, robot, result, figures)
        if config is not None:
            config.save(str(staging / "planner_config.txt"))
        _move_into_place(staging, target, force)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return target


def write_files(folder: Path, job, mesh, robot, result, figures: bool = True) -> List[str]:
    """Writes every output the result has into an existing folder; returns the file names."""
    written = ["report.json"]
    write_json(folder / "report.json", build_report(job, mesh, robot, result))
    if len(result.cell_jk):
        write_uv_grid_csv(folder / "uv_grid.csv", result)
        written.append("uv_grid.csv")
    if len(result.wp_cell) and len(result.poses) == len(result.wp_cell):
        write_waypoints_csv(folder / "waypoints.csv", result)
        written.append("waypoints.csv")
    if len(result.traj_time):
        write_trajectory_csv(folder / "trajectory.csv", result)
        written.append("trajectory.csv")
    if len(result.coat_thickness):
        write_coat_ply(folder / "coat.ply", job, mesh, result)
        written.append("coat.ply")
    if figures:
        from . import report  # matplotlib is imported only when figures are drawn

        if len(result.cell_jk):
            report.save_uv_grid(folder / "uv_grid.png", job, result)
            written.append("uv_grid.png")
        if len(result.wp_points):
            report.save_path(folder / "path.png", job, mesh, result)
            written.append("path.png")
        if len(result.coat_thickness):
            report.save_coat(folder / "coat.png", job, mesh, result)
            written.append("coat.png")
    return written


def _move_into_place(staging: Path, target: Path, force: bool) -> None:
    if not target.exists():
        os.rename(staging, target)
        return
    check_target(target, force)
    aside = _sibling(target, "old")
    os.rename(target, aside)
    try:
        os.rename(staging, target)
    except BaseException:
        os.rename(aside, target)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _sibling(target: Path, role: str) -> Path:
    """A hidden, unused name next to target (same filesystem, so rename() is atomic)."""
    return target.with_name(f".{target.name}.{role}-{uuid.uuid4().hex[:12]}")


# --- CSV ---------------------------------------------------------------------------------------


def _write_csv(path: Path, columns: Sequence[Tuple[Sequence[str], Any, str]]) -> None:
    """columns: (header names, array with one row per record, printf format) per block of columns."""
    rows = len(np.asarray(columns[0][1]))
    blocks, header, formats = [], [], []
    for names, values, fmt in columns:
        block = np.asarray(values, dtype=float).reshape(rows, len(names))
        blocks.append(block)
        header += names
        formats += [fmt] * len(names)
    data = np.hstack(blocks) if rows else np.zeros((0, len(header)))
    np.savetxt(path, data, fmt=formats, delimiter=",", header=",".join(header), comments="")


def _joint_names(prefix: str, count: int) -> List[str]:
    return [f"{prefix}{i + 1}" for i in range(count)]


def write_uv_grid_csv(path: Path, result) -> None:
    """One row per cell: j,k,u,v,x,y,z,nx,ny,nz,component (world frame)."""
    _write_csv(path, [
        (("j", "k"), result.cell_jk, "%d"),
        (("u", "v"), result.cell_uv, FLOAT_FORMAT),
        (("x", "y", "z"), result.cell_points, FLOAT_FORMAT),
        (("nx", "ny", "nz"), result.cell_normals, FLOAT_FORMAT),
        (("component",), result.cell_component, "%d"),
    ])


def tcp_quaternions(poses: np.ndarray) -> np.ndarray:
    """(M, 4) unit quaternions (w, x, y, z) of the rotations of (M, 4, 4) poses, with w >= 0."""
    if len(poses) == 0:
        return np.zeros((0, 4))
    from scipy.spatial.transform import Rotation  # scipy only when there are poses (a 0.5 s import)

    xyzw = Rotation.from_matrix(np.asarray(poses)[:, :3, :3]).as_quat()
    wxyz = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    return np.where(wxyz[:, :1] < 0, -wxyz, wxyz)


def write_waypoints_csv(path: Path, result) -> None:
    """i,pass,spray,u,v,hx,hy,hz,bx,by,bz,px,py,pz,qw,qx,qy,qz,psi_deg,off_part,q1..qN (world frame)."""
    poses = np.asarray(result.poses)
    joints = np.asarray(result.joints)
    _write_csv(path, [
        (("i",), np.arange(len(poses)), "%d"),
        (("pass",), result.wp_pass, "%d"),
        (("spray",), result.wp_spray, "%d"),
        (("u", "v"), result.wp_uv, FLOAT_FORMAT),
        (("hx", "hy", "hz"), result.wp_points, FLOAT_FORMAT),
        (("bx", "by", "bz"), result.wp_normals, FLOAT_FORMAT),
        (("px", "py", "pz"), poses[:, :3, 3] if len(poses) else np.zeros((0, 3)), FLOAT_FORMAT),
        (("qw", "qx", "qy", "qz"), tcp_quaternions(poses), FLOAT_FORMAT),
        (("psi_deg",), np.degrees(np.asarray(result.psi, dtype=float)), FLOAT_FORMAT),
        (("off_part",), result.wp_off_part, "%d"),  # 1: a pass's overshoot past the part's edge (spray on; 0 on the way back along it)
        (_joint_names("q", joints.shape[1]), joints, FLOAT_FORMAT),
    ])


def write_trajectory_csv(path: Path, result) -> None:
    """t,spray,q1..qN,dq1..dqN."""
    q = np.asarray(result.traj_q)
    _write_csv(path, [
        (("t",), result.traj_time, FLOAT_FORMAT),
        (("spray",), result.traj_spray, "%d"),
        (_joint_names("q", q.shape[1]), q, FLOAT_FORMAT),
        (_joint_names("dq", q.shape[1]), result.traj_dq, FLOAT_FORMAT),
    ])


# --- report.json -------------------------------------------------------------------------------


def stage_ran(result, stage: str) -> bool:
    """Whether `stage` ran: every stage up to and including the one that failed."""
    return not result.failed_stage or STAGES.index(stage) <= STAGES.index(result.failed_stage)


def build_report(job, mesh, robot, result) -> Dict[str, Any]:
    """report.json's content; a stage that did not run has null for its section."""
    statuses: Dict[str, int] = {}
    for status in result.cell_status:
        statuses[status] = statuses.get(status, 0) + 1
    report: Dict[str, Any] = {
        "feasible": bool(result.feasible),
        "reason": result.reason,
        "failed_stage": result.failed_stage,
        "timings_s": dict(result.timings_s),
        "mesh": {
            "file": job.resolved()["mesh"]["file"],
            "faces": len(mesh.faces),
            "vertices": len(mesh.vertices),
            "warnings": list(mesh.warnings),
        },
        "grid": {
            "cells": len(result.cell_jk),
            "du": result.du,
            "dv": result.dv,
            "components": result.num_components,
            "cell_status": statuses,
            "normal_sign": result.normal_sign,
            "uv_warnings": list(result.uv_warnings),
            "feasibility": dict(result.feasibility_stats),
        },
        "pattern": None,
        "path": None,
        "robot": {"name": robot.name, "dof": robot.dof, "joint_names": list(robot.joint_names),
                  "limits": {rate: list(getattr(robot.limits, rate)) for rate in ("lower", "upper", "velocity",
                                                                                  "acceleration", "jerk")},
                  "limit_warnings": list(robot.limit_warnings)},
        "versions": versions(),
        "job": job.resolved(),
    }
    if result.failed_stage in ("feasibility", "pattern"):  # pattern: the cells no sprayed motion covers
        report["infeasible_regions"] = infeasible_regions(result, list(robot.joint_names))
    if stage_ran(result, "pattern"):
        report["pattern"] = {
            "kind": job.task.pattern.kind,
            "spacing": job.task.pattern.spacing,
            "direction_deg": math.degrees(result.pattern_direction),
            "waypoints": len(result.wp_cell),
            "passes": result.pattern_passes,
            "breaks": result.pattern_breaks,
            "ok": bool(result.pattern_ok),
            "reason": result.pattern_reason,
            "note": result.pattern_note,
            "pieces": result.pattern_pieces,
            "detours": result.pattern_detours,
            "uncovered_cells": result.pattern_uncovered,
            "uncovered_jk": [[int(j), int(k)] for j, k in np.asarray(result.cell_jk).reshape(-1, 2)[
                np.asarray(result.pattern_uncovered_cells, dtype=int)]],
            "coverage_radius_m": result.pattern_coverage_radius,
        }
    if stage_ran(result, "path"):
        report["path"] = {
            "singularities_found": result.singularities_found,
            "singularities_fixed": result.singularities_fixed,
            "singularities": [dict(s) for s in result.singularities],
            "reason": result.path_reason,
            "failed_waypoint": result.failed_waypoint,
            "slowdowns": [dict(s) for s in result.slowdowns],
            **dict(result.metrics),
        }
        if len(result.traj_time):
            report["path"]["spot_speed"] = spot_speed_report(job, result)
    report["collision"] = {"enabled": job.collision.enabled, "margin_m": result.collision_margin,
                           "hit": result.collision}
    regions = collision_regions(result)
    if regions:
        report["infeasible_regions"] = list(report.get("infeasible_regions", [])) + regions
    if len(result.coat_thickness):
        report["coat"] = coat_report(job, result)
    return report


def region_evidence(result, region: Dict[str, Any], joint_names: List[str]) -> Dict[str, Any]:
    """A region's evidence for report.json: the blocking pair's cells (cell_a, cell_b) as [j, k] with
    their centres (cell_a_xyz, world frame, m), and what blocks: the joint by name (joint_name), or
    the constraint the straight motion between them fails (constraint)."""
    out = dict(region["evidence"])
    jk, points = np.asarray(result.cell_jk), np.asarray(result.cell_points)
    for key in ("cell_a", "cell_b"):
        if key in out:
            cell = int(out[key])
            out[key] = [int(jk[cell, 0]), int(jk[cell, 1])]
            out[key + "_xyz"] = [float(x) for x in points[cell]]
    if "joint" in out:
        out["joint"] = int(out["joint"])
        out["joint_name"] = joint_names[out["joint"]]
    elif "at_fraction" in out:
        out["constraint"] = region["cause"]
    return out


def infeasible_regions(result, joint_names: List[str]) -> List[Dict[str, Any]]:
    """Stage B's regions outside the start's component (or the pattern stage's uncovered cells): cells as
    [j, k], kind, evidence, reason."""
    jk = np.asarray(result.cell_jk)
    return [
        {
            "cells": [[int(jk[c, 0]), int(jk[c, 1])] for c in region["cells"]],
            "kind": region["kind"],
            "evidence": region_evidence(result, region, joint_names),
            "reason": region["reason"],
            "uv_min": list(region["uv_min"]),
            "uv_max": list(region["uv_max"]),
        }
        for region in result.infeasible_regions
    ]


def spot_speed_report(job, result) -> Dict[str, Any]:
    """path.spot_speed: the spray spot's speed measured on the timed samples against task.speed."""
    metrics = dict(result.metrics)
    return {
        "target_m_s": job.task.speed,
        "within_5pct_on_pass": metrics["spot_within_5pct_on_pass"],
        "min_on_pass_m_s": metrics["spot_min_on_pass_m_s"],
        "slowdowns": [dict(s) for s in result.slowdowns],
    }


def collision_regions(result) -> List[Dict[str, Any]]:
    """The infeasible_regions entry of kind `collision`: the cell of the colliding waypoint (or the cell
    Stage B names), with the bodies, their distance (m, negative = overlap) and the waypoint."""
    hit = result.collision
    if hit is None or result.feasible:
        return []
    cell = hit["cell"] if hit["cell"] >= 0 else int(np.asarray(result.wp_cell)[hit["waypoint"]])
    jk = np.asarray(result.cell_jk)[cell]
    evidence = {"bodies": list(hit["bodies"]), "distance": hit["distance"], "threshold": hit["threshold"],
                "waypoint": hit["waypoint"] if hit["waypoint"] >= 0 else None,
                "time_s": hit["time"] if hit["sample"] >= 0 else None}
    return [{"cells": [[int(jk[0]), int(jk[1])]], "kind": "collision", "evidence": evidence}]


def coat_report(job, result) -> Dict[str, Any]:
    """report.json `coat`: the area-weighted figures over the surface inside the boundary band."""
    return {**dict(result.coat), "band_m": job.spray.width / 2, "profile": job.spray.profile,
            "spacing_ripple": _core.predicted_ripple(job.spray.options(), job.task.pattern.spacing)}


def write_coat_ply(path: Path, job, mesh, result) -> None:
    """The mesh in the world frame (m) with the per-vertex float property `thickness` (micrometres),
    binary little-endian PLY."""
    pose = job.mesh.pose.matrix()
    vertices = np.asarray(mesh.vertices, dtype=float) @ pose[:3, :3].T + pose[:3, 3]
    faces = np.asarray(mesh.faces, dtype=np.int32)
    vertex = np.empty(len(vertices), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("thickness", "<f4")])
    vertex["x"], vertex["y"], vertex["z"] = vertices.T
    vertex["thickness"] = np.asarray(result.coat_thickness, dtype=float)
    face = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    face["n"], face["v"] = 3, faces
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment freecover coat: world frame, metres; thickness in micrometres\n"
        f"element vertex {len(vertex)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property float thickness\n"
        f"element face {len(face)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as out:
        out.write(header.encode("ascii"))
        out.write(vertex.tobytes())
        out.write(face.tobytes())


def versions() -> Dict[str, str]:
    import trimesh

    return {
        "freecover": _core.__version__,
        "numpy": np.__version__,
        "trimesh": trimesh.__version__,
        "python": platform.python_version(),
    }


def _jsonable(value: Any) -> Any:
    """Plain JSON types; numpy scalars and arrays converted, non-finite floats as null."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def write_json(path: Path, data: Dict[str, Any]) -> None:
    text = json.dumps(_jsonable(data), sort_keys=True, indent=2, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")

