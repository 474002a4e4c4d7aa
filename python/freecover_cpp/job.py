"""job.yaml: parsing with file:line error messages, the resolved job, and the C++ PlannerConfig.

Lengths are metres and angles radians inside; a job file gives angles in degrees only under
keys ending in ``_deg``. ``mesh.units`` scales the mesh file and ``surface.frame.xyz`` (both in
the part's own coordinates); every other length in the file is in metres.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import yaml

from . import _core
from .mesh_io import UNIT_SCALE
SURFACE_TYPES = ("SoT", "SoR", "SoTR")
TOOL_SIDES = ("auto", "normals", "flip")
PATTERN_KINDS = ("raster", "spiral", "dual_spiral")
SEARCH_VARIANTS = ("ik_walk", "paper", "pseudo_inverse")
TOOL_ROLLS = ("travel_direction", "minimal_change")
# Franka's "ready" configuration, the default seed for the builtin Panda models (rad).
READY_POSE = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)


class JobError(_core.InvalidInputError):
    """A job file that cannot be run; the message is one line: ``file:line: key.path: problem``."""


# ---------------------------------------------------------------------------------------------
# The resolved job: a tree of dataclasses, SI units except the *_deg fields kept as in the file.


@dataclass(frozen=True)
class Pose:
    """A rigid transform given as xyz (in the units of its context) and URDF roll-pitch-yaw (deg)."""

    xyz: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self, scale: float = 1.0) -> np.ndarray:
        """4x4 transform; xyz is multiplied by scale (to metres); R = Rz(yaw) Ry(pitch) Rx(roll)."""
        roll, pitch, yaw = np.radians(self.rpy_deg)
        cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        t = np.eye(4)
        t[:3, :3] = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
        t[:3, 3] = np.asarray(self.xyz) * scale
        return t

    def as_dict(self) -> Dict[str, List[float]]:
        return {"xyz": list(self.xyz), "rpy_deg": list(self.rpy_deg)}


@dataclass(frozen=True)
class MeshSpec:
    file: Path  # absolute
    units: str = "m"
    pose: Pose = Pose()  # mesh frame in the robot base frame, xyz in metres

    @property
    def scale(self) -> float:
        """Metres per mesh unit."""
        return UNIT_SCALE[self.units]


@dataclass(frozen=True)
class SurfaceSpec:
    type: str
    frame: Pose = Pose()  # S_f in mesh coordinates, xyz in mesh units
    tool_side: str = "auto"


@dataclass(frozen=True)
class RobotSpec:
    model: Optional[str] = "panda"  # builtin name, None when urdf is given
    urdf: Optional[Path] = None  # absolute
    base_link: Optional[str] = None
    tip_link: Optional[str] = None
    tool: Pose = Pose(xyz=(0.0, 0.0, 0.10))  # TCP in the tip link frame, metres
    start: Tuple[float, ...] = READY_POSE  # rad


@dataclass(frozen=True)
class PatternSpec:
    kind: str = "raster"
    spacing: float = 0.03  # m
    direction_deg: Optional[float] = None  # None = auto
    direction_step_deg: float = 5.0


@dataclass(frozen=True)
class TaskSpec:
    offset: float = 0.10  # m
    max_angle_deg: float = 10.0
    offset_tolerance: float = 0.0  # m, 0 = derived from the joint step
    cell: Tuple[float, float] = (0.01, 0.01)  # du, dv in m
    pattern: PatternSpec = PatternSpec()
    speed: float = 0.10  # m/s


@dataclass(frozen=True)
class FeasibilitySpec:
    step_deg: float = 0.5
    seed: int = 1
    max_jcells_per_pair: int = 20000
    max_jcells_per_edge: int = 2000  # ik_walk: budget of a search that can only add an edge of G
    variant: str = "ik_walk"


@dataclass(frozen=True)
class PathSpec:
    roll: str = "travel_direction"
    epsilon: float = 0.05
    max_smoothing_rounds: int = 20


@dataclass(frozen=True)
class TimingSpec:
    sample_period: float = 0.01  # s


@dataclass(frozen=True)
class PlacementSpec:
    """The ranges `place` searches (robot base frame, m and deg); None = the search's default.
    x, y place the centre of the part's bounding box, z (or one of heights) its lowest point;
    yaw_deg turns the part, as given, about the vertical through that centre."""

    x: Optional[Tuple[float, float]] = None
    y: Optional[Tuple[float, float]] = None
    z: Optional[Tuple[float, float]] = None
    heights: Optional[Tuple[float, ...]] = None
    yaw_deg: Optional[Tuple[float, float]] = None
    step: Optional[Tuple[float, float, float, float]] = None  # dx, dy, dz (m), dyaw (deg): coarse steps


@dataclass(frozen=True)
class Job:
    """A parsed, validated job.yaml with every default filled in."""

    path: Path  # the job file, absolute
    source: str  # the job file as the user named it, for messages
    mesh: MeshSpec
    surface: SurfaceSpec
    robot: RobotSpec
    task: TaskSpec
    feasibility: FeasibilitySpec
    path_options: PathSpec
    timing: TimingSpec
    output: Path  # absolute
    lines: Mapping[str, int] = field(default_factory=dict, compare=False, repr=False)  # key path -> line
    placement: Optional[PlacementSpec] = None  # the `placement:` section, for `place`

    def error(self, key: str, message: str) -> JobError:
        """A JobError pointing at `key` (a dotted path) in the job file."""
        return JobError(f"{self.source}:{self.lines.get(key, 1)}: {key}: {message}")

    def robot_model(self) -> "_core.RobotModel":
        """The robot the job names; a bad URDF or model name is a JobError at that key."""
        try:
            if self.robot.urdf is not None:
                return _core.RobotModel.from_urdf(str(self.robot.urdf), self.robot.base_link, self.robot.tip_link)
            return _core.RobotModel.builtin(self.robot.model)
        except _core.RobotModelError as exc:
            raise self.error("robot.urdf" if self.robot.urdf is not None else "robot.model", str(exc)) from None

    def to_config(self, mesh=None) -> "_core.PlannerConfig":
        """The C++ PlannerConfig, SI units. With `mesh` (an fc.Mesh in metres, mesh frame), the surface
        frame is also checked to lie near the part, which catches a frame given in the wrong units."""
        robot = self.robot_model()
        if len(self.robot.start) != robot.dof:
            raise self.error(
                "robot.start", f"expected {robot.dof} joint values for {robot.name}, got {len(self.robot.start)}"
            )
        if mesh is not None:
            self._check_frame_near(np.asarray(mesh.vertices))
        cfg = _core.PlannerConfig()
        cfg.robot = robot
        cfg.tool = self.robot.tool.matrix()
        cfg.start = np.array(self.robot.start, dtype=float)
        cfg.mesh_pose = self.mesh.pose.matrix()
        cfg.surface_type = self.surface.type
        cfg.surface_frame = self.surface.frame.matrix(scale=self.mesh.scale)
        cfg.tool_side = self.surface.tool_side
        cfg.task.offset = self.task.offset
        cfg.task.max_angle = math.radians(self.task.max_angle_deg)
        cfg.task.offset_tolerance = self.task.offset_tolerance
        cfg.du, cfg.dv = self.task.cell
        pattern = self.task.pattern
        cfg.pattern.kind = pattern.kind
        cfg.pattern.spacing = pattern.spacing
        cfg.pattern.direction = None if pattern.direction_deg is None else math.radians(pattern.direction_deg)
        cfg.pattern.direction_step = math.radians(pattern.direction_step_deg)
        cfg.speed = self.task.speed
        cfg.feasibility.step = math.radians(self.feasibility.step_deg)
        cfg.feasibility.seed = self.feasibility.seed
        cfg.feasibility.max_jcells_per_pair = self.feasibility.max_jcells_per_pair
        cfg.feasibility.max_jcells_per_edge = self.feasibility.max_jcells_per_edge
        cfg.feasibility.variant = self.feasibility.variant
        cfg.path.roll = self.path_options.roll
        cfg.path.epsilon = self.path_options.epsilon
        cfg.path.max_smoothing_rounds = self.path_options.max_smoothing_rounds
        cfg.timing.sample_period = self.timing.sample_period
        return cfg

    def _check_frame_near(self, vertices: np.ndarray) -> None:
        # An S_f origin far beyond the part's own size is almost always a units mix-up (a frame in
        # mm with units m); ten part diameters leaves room for the axis of a shallow SoR arc.
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        size = float(np.linalg.norm(hi - lo))
        origin = np.asarray(self.surface.frame.xyz) * self.mesh.scale
        distance = float(np.linalg.norm(origin - np.clip(origin, lo, hi)))
        if distance > max(1.0, 10.0 * size):
            raise self.error(
                "surface.frame.xyz",
                f"S_f origin is {distance:.3g} m from the part, which is {size:.3g} m across; "
                f"xyz is in mesh.units ({self.mesh.units})",
            )

    def resolved(self, base_dir: Optional[os.PathLike] = None) -> Dict[str, Any]:
        """The job as plain data with every default filled in, in job.yaml's layout and units.
        File paths are relative to base_dir (default: the job file's folder)."""
        base = Path(base_dir) if base_dir is not None else self.path.parent

        def rel(p: Optional[Path]) -> Optional[str]:
            return None if p is None else Path(os.path.relpath(p, base)).as_posix()

        r, t, p = self.robot, self.task, self.task.pattern
        return {
            "mesh": {"file": rel(self.mesh.file), "units": self.mesh.units, "pose": self.mesh.pose.as_dict()},
            "surface": {"type": self.surface.type, "frame": self.surface.frame.as_dict(), "tool_side": self.surface.tool_side},
            "robot": {
                "model": r.model,
                "urdf": rel(r.urdf),
                "base_link": r.base_link,
                "tip_link": r.tip_link,
                "tool": r.tool.as_dict(),
                "start": list(r.start),
            },
            "task": {
                "offset": t.offset,
                "max_angle_deg": t.max_angle_deg,
                "offset_tolerance": t.offset_tolerance,
                "cell": list(t.cell),
                "pattern": {
                    "kind": p.kind,
                    "spacing": p.spacing,
                    "direction_deg": "auto" if p.direction_deg is None else p.direction_deg,
                    "direction_step_deg": p.direction_step_deg,
                },
                "speed": t.speed,
            },
            "feasibility": dataclasses.asdict(self.feasibility),
            "path": dataclasses.asdict(self.path_options),
            "timing": dataclasses.asdict(self.timing),
            "output": rel(self.output),
            **({} if self.placement is None else {"placement": _placement_dict(self.placement)}),
        }

    def with_output(self, output: os.PathLike) -> "Job":
        """The same job writing to another output directory."""
        return dataclasses.replace(self, output=Path(output).resolve())


def dump_job(data: Mapping[str, Any], path: os.PathLike) -> None:
    """Writes `data` (as from Job.resolved(base_dir=Path(path).parent)) as a job.yaml that load_job
    reads back to the same job. Relative paths in data are relative to path's folder."""
    text = yaml.safe_dump(_plain(data), sort_keys=False, default_flow_style=None, width=100)
    Path(path).write_text("# freecover job\n" + text, encoding="utf-8")


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return value.as_posix()
    return value


# ---------------------------------------------------------------------------------------------
# Parsing: yaml.compose keeps every node's line, so each error can name file, key path and line.

class _Node:
    """A YAML node with its dotted key path, for reading values and reporting errors."""

    def __init__(self, node: Optional[yaml.Node], key: str, source: str, line: int, lines: Dict[str, int]):
        self.node = node  # None for a key the file does not give
        self.key = key
        self.source = source
        self.line = line  # the key's line (the parent's for a missing key)
        self.lines = lines
        lines[key] = line

    def fail(self, message: str) -> JobError:
        where = f"{self.key}: " if self.key else ""
        return JobError(f"{self.source}:{self.line}: {where}{message}")

    @property
    def is_null(self) -> bool:
        return self.node is None or (isinstance(self.node, yaml.ScalarNode) and self.node.tag == "tag:yaml.org,2002:null")

    def value(self) -> Any:
        """The Python value of the node; a value PyYAML cannot build is a JobError here."""
        try:
            return yaml.SafeLoader("").construct_object(self.node, deep=True)
        # e.g. an unknown !!tag, "!!int abc"; PyYAML raises KeyError for "!!bool maybe"
        except (yaml.YAMLError, ValueError, KeyError) as exc:
            problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [type(exc).__name__])[0]
            raise self.fail(f"cannot read this value: {problem}") from None

    def describe(self) -> str:
        if isinstance(self.node, yaml.MappingNode):
            return "a mapping"
        if isinstance(self.node, yaml.SequenceNode):
            return "a list"
        return repr(self.value())

    def mapping(self, keys: Sequence[str], required: Sequence[str] = ()) -> Dict[str, "_Node"]:
        """The children of a mapping node, by key; unknown and duplicate keys are errors."""
        if self.is_null:
            children: Dict[str, _Node] = {}
        elif not isinstance(self.node, yaml.MappingNode):
            raise self.fail(f"expected a mapping with keys {', '.join(keys)}, got {self.describe()}")
        else:
            children = {}
            for key_node, value_node in self.node.value:
                key = _Node(key_node, self.key, self.source, key_node.start_mark.line + 1, {})
                name = key.value()
                if not isinstance(name, str):  # "? {a: 1}" or "[1, 2]: x": YAML allows any key
                    if not self.key:
                        raise JobError(f"{self.source}:{key.line}: the job file is not a mapping of names: "
                                       f"a key is {key.describe()}")
                    raise key.fail(f"a key must be a name, got {key.describe()}")
                path = f"{self.key}.{name}" if self.key else str(name)
                child = _Node(value_node, path, self.source, key_node.start_mark.line + 1, self.lines)
                if name not in keys:
                    close = difflib.get_close_matches(str(name), keys, n=1, cutoff=0.6)
                    hint = f"; did you mean '{close[0]}'?" if close else f"; valid keys: {', '.join(keys)}"
                    raise child.fail("unknown key" + hint)
                if name in children:
                    raise child.fail("duplicate key")
                children[name] = child
        for name in keys:
            if name not in children:
                path = f"{self.key}.{name}" if self.key else name
                children[name] = _Node(None, path, self.source, self.line, self.lines)
                if name in required:
                    raise children[name].fail("required key missing")
        return children

    def number(self, default: float, unit: str = "") -> float:
        if self.is_null:
            return default
        value = self.value()
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(f"expected a number{' (' + unit + ')' if unit else ''}, got {self.describe()}")
        if not math.isfinite(value):
            raise self.fail(f"must be finite, got {value}")
        return float(value)

    def positive(self, default: float, unit: str = "") -> float:
        value = self.number(default, unit)
        if value <= 0:
            raise self.fail(f"must be > 0{' ' + unit if unit else ''}, got {_fmt(value)}")
        return value

    def between(self, default: float, low: float, high: float, unit: str = "") -> float:
        """A number strictly between low and high."""
        value = self.number(default, unit)
        if not low < value < high:
            raise self.fail(f"must be between {_fmt(low)} and {_fmt(high)} (exclusive), got {_fmt(value)}")
        return value

    def integer(self, default: int, minimum: int, maximum: int = 2**63 - 1) -> int:
        """An integer in [minimum, maximum]; the default maximum is what the C++ side (int64) holds."""
        if self.is_null:
            return default
        value = self.value()
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(f"expected an integer, got {self.describe()}")
        if value < minimum:
            raise self.fail(f"must be >= {minimum}, got {value}")
        if value > maximum:
            raise self.fail(f"must be <= {maximum}, got {value}")
        return value

    def string(self, default: Optional[str]) -> Optional[str]:
        if self.is_null:
            return default
        value = self.value()
        if not isinstance(value, str):
            raise self.fail(f"expected a string, got {self.describe()}")
        return value

    def choice(self, default: str, choices: Sequence[str]) -> str:
        """One of `choices`, matched case-insensitively and returned as spelled in `choices`."""
        value = self.string(default)
        for choice in choices:
            if value.lower() == choice.lower():
                return choice
        raise self.fail(f"must be one of {', '.join(choices)}, got {value!r}")

    def numbers(self, default: Optional[Sequence[float]], count: Optional[int], unit: str = "") -> Tuple[float, ...]:
        """A list of numbers (exactly `count` of them unless count is None)."""
        if self.is_null:
            if default is None:
                raise self.fail("required key missing")
            return tuple(default)
        if not isinstance(self.node, yaml.SequenceNode):
            raise self.fail(f"expected a list of {count or 'N'} numbers, got {self.describe()}")
        items = [
            _Node(item, f"{self.key}[{i}]", self.source, item.start_mark.line + 1, self.lines).number(0.0, unit)
            for i, item in enumerate(self.node.value)
        ]
        if count is not None and len(items) != count:
            raise self.fail(f"expected {count} numbers, got {len(items)}")
        return tuple(items)

    def file(self, base: Path, required: bool) -> Optional[Path]:
        """An existing file, relative to base."""
        name = self.string(None)
        if name is None:
            if required:
                raise self.fail("required key missing")
            return None
        if "\0" in name:
            raise self.fail(f"not a file name (it contains a NUL character): {name!r}")
        path = (base / name).resolve()
        if not path.is_file():
            raise self.fail(f"no such file '{name}' (looked for {path})")
        return path


def _fmt(value: float) -> str:
    return f"{value:g}"


def load_job(path: os.PathLike) -> Job:
    """Parses and validates a job.yaml. Raises JobError ("file:line: key: problem") for any
    problem in it, FileNotFoundError when the job file itself does not exist."""
    source = str(path)
    job_path = Path(path).resolve()
    try:
        text = Path(path).read_text(encoding="utf-8")  # a missing file is named as the user gave it
    except UnicodeDecodeError as exc:
        line = exc.object[: exc.start].count(b"\n") + 1
        raise JobError(f"{source}:{line}: the job file is not UTF-8 text (byte {exc.start}); it must be YAML text") from None
    try:
        document = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = mark.line + 1 if mark is not None else 1
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise JobError(f"{source}:{line}: YAML syntax error: {problem}") from None
    lines: Dict[str, int] = {}
    root = _Node(document, "", source, document.start_mark.line + 1 if document else 1, lines)
    if root.is_null:
        raise JobError(f"{source}:1: the job file is empty; it needs at least mesh.file and surface.type")
    if not isinstance(document, yaml.MappingNode):
        raise JobError(f"{source}:{root.line}: the job file is not a mapping of sections (mesh, surface, ...), "
                       f"it is {root.describe()}")
    sections = root.mapping(
        ("mesh", "surface", "robot", "task", "feasibility", "path", "timing", "output", "placement"), required=("mesh", "surface")
    )
    base = job_path.parent
    output = sections["output"].string(None)
    return Job(
        path=job_path,
        source=source,
        mesh=_parse_mesh(sections["mesh"], base),
        surface=_parse_surface(sections["surface"]),
        robot=_parse_robot(sections["robot"], base),
        task=_parse_task(sections["task"]),
        feasibility=_parse_feasibility(sections["feasibility"]),
        path_options=_parse_path(sections["path"]),
        timing=_parse_timing(sections["timing"]),
        output=(base / output).resolve() if output is not None else (base / "out" / job_path.stem).resolve(),
        lines=lines,
        placement=None if sections["placement"].is_null else _parse_placement(sections["placement"]),
    )


def _parse_pose(node: _Node, default: Pose, scale_unit: str) -> Pose:
    keys = node.mapping(("xyz", "rpy_deg"))
    return Pose(
        xyz=keys["xyz"].numbers(default.xyz, 3, scale_unit),
        rpy_deg=keys["rpy_deg"].numbers(default.rpy_deg, 3, "deg"),
    )


def _parse_mesh(node: _Node, base: Path) -> MeshSpec:
    keys = node.mapping(("file", "units", "pose"), required=("file",))
    return MeshSpec(
        file=keys["file"].file(base, required=True),
        units=keys["units"].choice("m", tuple(UNIT_SCALE)),
        pose=_parse_pose(keys["pose"], Pose(), "m"),
    )


def _parse_surface(node: _Node) -> SurfaceSpec:
    keys = node.mapping(("type", "frame", "tool_side"), required=("type",))
    return SurfaceSpec(
        type=keys["type"].choice("", SURFACE_TYPES),
        frame=_parse_pose(keys["frame"], Pose(), "mesh units"),
        tool_side=keys["tool_side"].choice("auto", TOOL_SIDES),
    )


def _parse_robot(node: _Node, base: Path) -> RobotSpec:
    keys = node.mapping(("model", "urdf", "base_link", "tip_link", "tool", "start"))
    urdf = keys["urdf"].file(base, required=False)
    model = keys["model"].string(None)
    if urdf is not None:
        if model is not None:
            raise keys["model"].fail("give either robot.model or robot.urdf, not both")
        for link in ("base_link", "tip_link"):
            if keys[link].string(None) is None:
                raise keys[link].fail("required when robot.urdf is given")
        start = keys["start"].numbers(None, None, "rad")
    else:
        for link in ("base_link", "tip_link"):
            if not keys[link].is_null:
                raise keys[link].fail("only used with robot.urdf")
        start = keys["start"].numbers(READY_POSE, None, "rad")
    return RobotSpec(
        model=None if urdf is not None else (model if model is not None else "panda"),
        urdf=urdf,
        base_link=keys["base_link"].string(None),
        tip_link=keys["tip_link"].string(None),
        tool=_parse_pose(keys["tool"], RobotSpec.tool, "m"),
        start=start,
    )


def _parse_task(node: _Node) -> TaskSpec:
    keys = node.mapping(("offset", "max_angle_deg", "offset_tolerance", "cell", "pattern", "speed"))
    cell_node = keys["cell"]
    if cell_node.is_null or isinstance(cell_node.node, yaml.SequenceNode):
        cell = cell_node.numbers(TaskSpec.cell, 2, "m")
    else:
        cell = (cell_node.number(0.0, "m"),) * 2
    if min(cell) <= 0:
        raise cell_node.fail(f"cell sizes must be > 0 m, got {', '.join(_fmt(c) for c in cell)}")
    tolerance = keys["offset_tolerance"].number(TaskSpec.offset_tolerance, "m")
    if tolerance < 0:
        raise keys["offset_tolerance"].fail(f"must be >= 0 m (0 = automatic), got {_fmt(tolerance)}")
    return TaskSpec(
        offset=keys["offset"].positive(TaskSpec.offset, "m"),
        max_angle_deg=keys["max_angle_deg"].between(TaskSpec.max_angle_deg, 0.0, 90.0, "deg"),
        offset_tolerance=tolerance,
        cell=cell,
        pattern=_parse_pattern(keys["pattern"]),
        speed=keys["speed"].positive(TaskSpec.speed, "m/s"),
    )


def _parse_pattern(node: _Node) -> PatternSpec:
    keys = node.mapping(("kind", "spacing", "direction_deg", "direction_step_deg"))
    direction = keys["direction_deg"]
    direction_deg = None
    if not direction.is_null and direction.value() != "auto":
        if isinstance(direction.value(), str):
            raise direction.fail(f"expected 'auto' or a number (deg), got {direction.describe()}")
        direction_deg = direction.number(0.0, "deg")
    step = keys["direction_step_deg"].number(PatternSpec.direction_step_deg, "deg")
    if not 0 < step <= 180:
        raise keys["direction_step_deg"].fail(f"must be in (0, 180] deg, got {_fmt(step)}")
    return PatternSpec(
        kind=keys["kind"].choice(PatternSpec.kind, PATTERN_KINDS),
        spacing=keys["spacing"].positive(PatternSpec.spacing, "m"),
        direction_deg=direction_deg,
        direction_step_deg=step,
    )


def _parse_feasibility(node: _Node) -> FeasibilitySpec:
    keys = node.mapping(("step_deg", "seed", "max_jcells_per_pair", "max_jcells_per_edge", "variant"))
    return FeasibilitySpec(
        step_deg=keys["step_deg"].positive(FeasibilitySpec.step_deg, "deg"),
        seed=keys["seed"].integer(FeasibilitySpec.seed, 0),
        max_jcells_per_pair=keys["max_jcells_per_pair"].integer(FeasibilitySpec.max_jcells_per_pair, 1),
        max_jcells_per_edge=keys["max_jcells_per_edge"].integer(FeasibilitySpec.max_jcells_per_edge, 1),
        variant=keys["variant"].choice(FeasibilitySpec.variant, SEARCH_VARIANTS),
    )


def _parse_path(node: _Node) -> PathSpec:
    keys = node.mapping(("roll", "epsilon", "max_smoothing_rounds"))
    epsilon = keys["epsilon"].number(PathSpec.epsilon)
    if not 0 < epsilon <= 1:
        raise keys["epsilon"].fail(f"must be in (0, 1] (a fraction of a segment), got {_fmt(epsilon)}")
    return PathSpec(
        roll=keys["roll"].choice(PathSpec.roll, TOOL_ROLLS),
        epsilon=epsilon,
        max_smoothing_rounds=keys["max_smoothing_rounds"].integer(PathSpec.max_smoothing_rounds, 0),
    )


def _parse_timing(node: _Node) -> TimingSpec:
    keys = node.mapping(("sample_period",))
    return TimingSpec(sample_period=keys["sample_period"].positive(TimingSpec.sample_period, "s"))


def _parse_placement(node: _Node) -> PlacementSpec:
    keys = node.mapping(("x", "y", "z", "heights", "yaw_deg", "step"))
    if not keys["z"].is_null and not keys["heights"].is_null:
        raise keys["heights"].fail("give either placement.z (a range) or placement.heights (a list), not both")
    ranges = {}
    for name, unit in (("x", "m"), ("y", "m"), ("z", "m"), ("yaw_deg", "deg")):
        if not keys[name].is_null:
            lo, hi = keys[name].numbers(None, 2, unit)
            if lo > hi:
                raise keys[name].fail(f"expected [low, high] with low <= high, got [{_fmt(lo)}, {_fmt(hi)}]")
            ranges[name] = (lo, hi)
    heights = None
    if not keys["heights"].is_null:
        heights = keys["heights"].numbers(None, None, "m")
        if not heights:
            raise keys["heights"].fail("expected at least one height (m)")
    step = None
    if not keys["step"].is_null:
        step = keys["step"].numbers(None, 4, "m, m, m, deg")
        if min(step) <= 0:
            raise keys["step"].fail(f"steps must be > 0, got {', '.join(_fmt(s) for s in step)}")
    return PlacementSpec(heights=heights, step=step, **ranges)


def _placement_dict(spec: PlacementSpec) -> Dict[str, Any]:
    return {k: list(v) for k, v in dataclasses.asdict(spec).items() if v is not None}
