"""The job being edited in the interface and what is computed from it, without any drawing.

The edited job is kept as plain data in job.yaml's layout. Whatever is planned goes through
dump_job + load_job first, the same parser `run` uses, so a saved job reproduces the plan exactly
and a bad value gets the parser's own message. Saving works like an editor's "Save as": the edited
job then belongs to the saved file (its relative paths and its default output next to it).
"""

from __future__ import annotations

import copy
import dataclasses
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
import trimesh

from .. import _core
from ..job import UNIT_SCALE, Job, Pose, dump_job, load_job
from ..mesh_io import load_mesh
from ..outputs import build_report
from .curve_check import CurveDiagnosis, diagnose_c0

ProgressCallback = Callable[[str, float], None]


@dataclass
class PlanOutcome:
    """A plan of the job as it was when planning started, with the report `run` would write."""

    job: Job
    mesh: Any  # fc.Mesh
    robot: Any  # fc.RobotModel
    result: Any  # fc.PlanResult
    report: dict

    def for_job(self, job: Job) -> "PlanOutcome":
        """The same plan filed under `job` (same plan inputs, another file or output), report rebuilt."""
        return dataclasses.replace(self, job=job, report=build_report(job, self.mesh, self.robot, self.result))


def plan_inputs(job: Job) -> Job:
    """The job without what does not change the plan (where its file and its output are), to compare plans."""
    return dataclasses.replace(job, path=Path("job.yaml"), source="", output=Path("out"))


def _absolute_paths(data: dict, job: Job) -> dict:
    """`data` with file paths absolute, so the edited job does not depend on where it is written."""
    data["mesh"]["file"] = str(job.mesh.file)
    if job.robot.urdf is not None:
        data["robot"]["urdf"] = str(job.robot.urdf)
    data["output"] = str(job.output)
    return data


def _child(node: Any, part: str, key: str) -> Any:
    """One step down a key path: a mapping key, or a list index."""
    try:
        return node[int(part)] if isinstance(node, list) else node[part]
    except (KeyError, IndexError, ValueError, TypeError):
        raise KeyError(f"{key} is not a job.yaml key") from None


def _job_message(error: Exception) -> str:
    """A JobError's text without the temporary file's name: "task.offset: must be > 0 m, got -0.1"."""
    text = str(error)
    parts = text.split(": ", 1)
    return parts[1] if len(parts) == 2 and ":" in parts[0] else text


class Session:
    """The edited job, its mesh and the results of the last computations. Thread-safe: every public
    method may be called from any thread."""

    def __init__(self, job_path: str | Path):
        job = load_job(job_path)
        self._source = job
        self._job_file = job.path  # the file the edited job belongs to
        self._data = _absolute_paths(job.resolved(), job)
        self._lock = threading.RLock()
        self._meshes: dict[tuple[str, str], tuple[Any, trimesh.Trimesh]] = {}

    # -- the edited job ------------------------------------------------------------------------

    @property
    def source_job(self) -> Job:
        """The job file the session was opened with."""
        return self._source

    def data(self) -> dict:
        """A copy of the edited job, in job.yaml's layout (file paths absolute)."""
        with self._lock:
            return copy.deepcopy(self._data)

    def get(self, key: str) -> Any:
        """The value at a dotted key path such as "task.pattern.spacing" or "surface.frame.xyz.0"."""
        with self._lock:
            node = self._data
            for part in key.split("."):
                node = _child(node, part, key)
            return copy.deepcopy(node)

    def set(self, key: str, value: Any) -> None:
        """Sets the value at a dotted key path, which must exist in job.yaml's layout."""
        with self._lock:
            *parents, leaf = key.split(".")
            node = self._data
            for part in parents:
                node = _child(node, part, key)
            _child(node, leaf, key)  # the key must exist already
            node[int(leaf) if isinstance(node, list) else leaf] = copy.deepcopy(value)

    def job(self) -> Job:
        """The edited job parsed as `run` parses a file, filed under its job file; a bad value
        raises InvalidInputError naming its key."""
        with self._lock:
            data, job_file = self.data(), self._job_file
        with tempfile.TemporaryDirectory(prefix="freecover-gui-") as folder:
            path = Path(folder) / "job.yaml"
            dump_job(data, path)
            try:
                job = load_job(path)
            except _core.InvalidInputError as exc:
                raise _core.InvalidInputError(_job_message(exc)) from None
        return dataclasses.replace(job, path=job_file, source=str(job_file))

    def save(self, path: str | Path) -> Job:
        """Writes the edited job to `path` with file paths relative to it and its output next to it
        (out/<name>, run's default), and files the edited job under it. Returns the saved job."""
        path = Path(path).resolve()
        self.job()  # a bad value fails here, before the session changes
        with self._lock:
            self._job_file = path
            self._data["output"] = str(path.parent / "out" / path.stem)
            saved = self.job()
        path.parent.mkdir(parents=True, exist_ok=True)
        dump_job(saved.resolved(), path)
        return saved

    # -- geometry ------------------------------------------------------------------------------

    def mesh(self) -> Any:
        """The job's mesh (fc.Mesh, metres, mesh frame), loaded once per file and units."""
        return self._mesh_pair()[0]

    def _mesh_pair(self) -> tuple[Any, trimesh.Trimesh]:
        with self._lock:
            key = (self._data["mesh"]["file"], self._data["mesh"]["units"])
            if key not in self._meshes:
                mesh = load_mesh(key[0], units=key[1])
                tri = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), process=False)
                self._meshes[key] = (mesh, tri)
            return self._meshes[key]

    def surface_type(self) -> str:
        return self.get("surface.type")

    def surface_frame(self) -> np.ndarray:
        """S_f in the mesh frame, 4x4, metres."""
        with self._lock:
            frame = self._data["surface"]["frame"]
            scale = UNIT_SCALE[self._data["mesh"]["units"]]
            return Pose(tuple(frame["xyz"]), tuple(frame["rpy_deg"])).matrix(scale=scale)

    def mesh_pose(self) -> np.ndarray:
        """The mesh frame in the robot base frame, 4x4, metres."""
        pose = self.get("mesh.pose")
        return Pose(tuple(pose["xyz"]), tuple(pose["rpy_deg"])).matrix()

    def curve(self) -> CurveDiagnosis:
        """Curve C_0 for the current surface type and S_f, with its length and warnings."""
        mesh, tri = self._mesh_pair()
        surface_type, frame = self.surface_type(), self.surface_frame()
        points = np.asarray(_core.curve_c0(mesh, surface_type, frame), dtype=float).reshape(-1, 3)
        return diagnose_c0(tri, surface_type, frame, points)

    def grid(self) -> Any:
        """The uv grid (fc.UvGrid, mesh frame) for the current surface type, S_f and cell size."""
        job = self.job()
        return _core.build_uv_grid(self.mesh(), job.surface.type, frame=job.surface.frame.matrix(scale=job.mesh.scale),
                                   cell=tuple(job.task.cell))

    # -- planning ------------------------------------------------------------------------------

    def plan(self, progress: Optional[ProgressCallback] = None) -> PlanOutcome:
        """Plans the edited job as `run` does and builds the report `run` would write."""
        job = self.job()
        mesh = self.mesh()
        config = job.to_config(mesh)
        result = _core.Planner(config).plan(mesh, progress=progress)
        return PlanOutcome(job=job, mesh=mesh, robot=config.robot, result=result,
                           report=build_report(job, mesh, config.robot, result))
