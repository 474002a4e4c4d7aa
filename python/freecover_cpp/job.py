"""job.yaml: parsing with file:line error messages, the resolved job, and the C++ PlannerConfig.

Lengths are metres and angles radians inside; a job file gives angles in degrees only under
keys ending in ``_deg``. ``mesh.units`` scales the mesh file and ``surface.frame.xyz`` (both in
the part's own coordinates); every other length in the file is in metres.

``robot.limits`` (see LimitsSpec) replaces the robot model's velocity, acceleration and jerk limits
for every stage and the timer: factors ``velocity_scale``, ``acceleration_scale``, ``jerk_scale`` in
(0, 1], or per-joint lists ``velocity`` (rad/s), ``acceleration`` (rad/s^2), ``jerk`` (rad/s^3), one
value per joint. A URDF arm's acceleration and jerk limits, which URDF cannot hold, are freecover's
defaults until the job gives them (RobotModel.limit_warnings says which). ``robot.start`` must lie
within the position limits; an error names ``robot.start[i]`` and its line.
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
SEARCH_VARIANTS = ("continuation", "ik_walk", "paper", "pseudo_inverse")
TOOL_ROLLS = ("travel_direction", "minimal_change")
SPRAY_PROFILES = ("gaussian", "beta")
# The default pass spacing keeps the predicted coat ripple of straight passes within +-2 %; a
# spacing whose ripple exceeds +-10 % leaves visible stripes and is warned about.
FLAT_COAT_RIPPLE = 0.02
STRIPE_RIPPLE = 0.10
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


RATES = ("velocity", "acceleration", "jerk")
RATE_UNITS = {"velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}


@dataclass(frozen=True)
class LimitsSpec:
    """robot.limits: per-joint rate limits replacing the model's (rad/s, rad/s^2, rad/s^3; m/... for a
    prismatic joint), or factors in (0, 1] scaling them; a list and a scale of the same rate exclude
    each other. A list may lower a limit the URDF or datasheet states, never raise it; it may set any
    value where the model has only freecover's default (acceleration and jerk of a URDF arm)."""

    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    jerk_scale: float = 1.0
    velocity: Optional[Tuple[float, ...]] = None
    acceleration: Optional[Tuple[float, ...]] = None
    jerk: Optional[Tuple[float, ...]] = None

    def as_dict(self) -> Dict[str, Any]:
        """job.yaml's layout: for each rate its list when given, else its scale."""
        return {rate if getattr(self, rate) is not None else f"{rate}_scale":
                list(getattr(self, rate)) if getattr(self, rate) is not None else getattr(self, f"{rate}_scale")
                for rate in RATES}


@dataclass(frozen=True)
class BodySpec:
    """A collision body: box (size x, y, z), cylinder (radius, length: along z, from the frame's origin),
    sphere (radius) or mesh (file, units), placed by pose (metres, degrees)."""

    name: str
    kind: str  # box | cylinder | sphere | mesh
    size: Tuple[float, ...] = ()
    file: Optional[Path] = None  # mesh, absolute
    units: str = "m"
    pose: Pose = Pose()

    def to_core(self) -> "_core.CollisionBody":
        if self.kind == "box":
            shape = _core.CollisionShape.box(np.array(self.size))
        elif self.kind == "sphere":
            shape = _core.CollisionShape.sphere(self.size[0])
        elif self.kind == "cylinder":  # FCL's cylinder is centred: shift it to start at the frame's origin
            shape = _core.CollisionShape.cylinder(*self.size)
            return _core.CollisionBody(self.name, shape, self.pose.matrix() @ _shift_z(self.size[1] / 2))
        else:
            from .mesh_io import load_mesh

            mesh = load_mesh(self.file, units=self.units)
            shape = _core.CollisionShape.mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))
        return _core.CollisionBody(self.name, shape, self.pose.matrix())

    def as_dict(self, rel) -> Dict[str, Any]:
        out: Dict[str, Any] = {"name": self.name} if self.name != "tool" else {}
        if self.kind == "box":
            out["box"] = list(self.size)
        elif self.kind == "sphere":
            out["sphere"] = {"radius": self.size[0]}
        elif self.kind == "cylinder":
            out["cylinder"] = {"radius": self.size[0], "length": self.size[1]}
        else:
            out.update(mesh=rel(self.file), units=self.units)
        out["pose"] = self.pose.as_dict()
        return out


def _shift_z(dz: float) -> np.ndarray:
    t = np.eye(4)
    t[2, 3] = dz
    return t


# The job file's default tool body: a nozzle 20 mm in radius, 0.10 m out of the flange.
DEFAULT_TOOL_BODY = BodySpec("tool", "cylinder", (0.02, 0.10))


@dataclass(frozen=True)
class CollisionSpec:
    enabled: bool = True
    clearance: float = 0.01  # m, least tool-to-part distance
    self: bool = True
    allowed_pairs: Tuple[Tuple[str, str], ...] = ()


@dataclass(frozen=True)
class RobotSpec:
    model: Optional[str] = "panda"  # builtin name, None when urdf is given
    urdf: Optional[Path] = None  # absolute
    base_link: Optional[str] = None
    tip_link: Optional[str] = None
    tool: Pose = Pose(xyz=(0.0, 0.0, 0.10))  # TCP in the tip link frame, metres
    start: Tuple[float, ...] = READY_POSE  # rad
    limits: LimitsSpec = LimitsSpec()
    package_dirs: Tuple[Path, ...] = ()  # absolute: where package:// mesh URIs of the URDF are found
    tool_body: Optional[BodySpec] = DEFAULT_TOOL_BODY  # tip frame; None = no tool body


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
    allow_uncovered: bool = False  # plan on when cells lie beyond omega/2 (+ half a cell diagonal) of every pass


@dataclass(frozen=True)
class FeasibilitySpec:
    step_deg: float = 0.5
    seed: int = 1
    max_jcells_per_pair: int = 20000
    max_jcells_per_edge: int = 2000  # ik_walk: budget of a search that can only add an edge of G
    variant: str = "continuation"


@dataclass(frozen=True)
class PathSpec:
    # A spray nozzle is symmetric about its axis: the roll follows the arm (minimal change), and the
    # path is the walk on G that the feasibility check verified. travel_direction (a tool that must keep
    # its x axis along the travel) runs Algorithm 3 on its own poses, without that guarantee.
    roll: str = "minimal_change"
    epsilon: float = 0.05
    max_smoothing_rounds: int = 20


@dataclass(frozen=True)
class TimingSpec:
    sample_period: float = 0.01  # s


@dataclass(frozen=True)
class SpraySpec:
    profile: str = "gaussian"
    width: float = 0.06  # m, footprint diameter at the standoff (gaussian: holds 95 % of the flux)
    flow: float = 1.0  # film-build rate, micrometres * m^2 / s
    overshoot: Optional[float] = None  # m, None = auto (width / 2)
    beta: float = 2.0  # beta profile exponent, >= 1
    aspect: float = 1.0  # footprint width along TCP y / along TCP x

    def options(self) -> "_core.SprayOptions":
        """The C++ SprayOptions."""
        s = _core.SprayOptions()
        s.profile, s.width, s.flow, s.beta, s.aspect = self.profile, self.width, self.flow, self.beta, self.aspect
        s.overshoot = self.width / 2 if self.overshoot is None else self.overshoot  # auto: half the width
        return s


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
    spray: SpraySpec = SpraySpec()
    collision: CollisionSpec = CollisionSpec()
    obstacles: Tuple[BodySpec, ...] = ()  # cell.obstacles, robot base frame
    warnings: Tuple[str, ...] = ()  # "file:line: key: ..." for things that run but look wrong
    lines: Mapping[str, int] = field(default_factory=dict, compare=False, repr=False)  # key path -> line
    placement: Optional[PlacementSpec] = None  # the `placement:` section, for `place`

    def error(self, key: str, message: str) -> JobError:
        """A JobError pointing at `key` (a dotted path) in the job file."""
        return JobError(f"{self.source}:{self.lines.get(key, 1)}: {key}: {message}")

    def robot_model(self) -> "_core.RobotModel":
        """The robot the job names, with robot.limits applied; a bad URDF or model name is a JobError
        at that key, a bad limit one at robot.limits.RATE[i]. Acceleration and jerk limits that are
        still freecover's defaults (a URDF arm) are listed in the model's limit_warnings."""
        try:
            if self.robot.urdf is not None:
                robot = _core.RobotModel.from_urdf(str(self.robot.urdf), self.robot.base_link, self.robot.tip_link)
            else:
                robot = _core.RobotModel.builtin(self.robot.model)
        except _core.RobotModelError as exc:
            raise self.error("robot.urdf" if self.robot.urdf is not None else "robot.model", str(exc)) from None
        return self._with_job_limits(robot)

    def _with_job_limits(self, robot: "_core.RobotModel") -> "_core.RobotModel":
        spec, limits = self.robot.limits, robot.limits
        for rate in RATES:
            values = getattr(spec, rate)
            if values is None:
                continue
            key = f"robot.limits.{rate}"
            if len(values) != robot.dof:
                raise self.error(key, f"expected {robot.dof} values ({RATE_UNITS[rate]}, one per joint of "
                                      f"{robot.name}: {', '.join(robot.joint_names)}), got {len(values)}")
            model = np.asarray(getattr(limits, rate))
            defaulted = getattr(robot, f"default_{rate}") if rate != "velocity" else [False] * robot.dof
            for i, value in enumerate(values):
                if value > model[i] and not defaulted[i]:
                    raise self.error(f"{key}[{i}]", f"{_fmt(value)} {RATE_UNITS[rate]} is above "
                                     f"{robot.joint_names[i]}'s limit {_fmt(model[i])} {RATE_UNITS[rate]} of the "
                                     f"robot model; robot.limits may only lower it")
            setattr(limits, rate, np.asarray(values, dtype=float))
        robot = robot.with_limits(limits)
        return robot.with_scaled_limits(spec.velocity_scale, spec.acceleration_scale, spec.jerk_scale)

    def _check_start_within_limits(self, robot: "_core.RobotModel") -> None:
        limits = robot.limits
        for i, value in enumerate(self.robot.start):
            if not limits.lower[i] <= value <= limits.upper[i]:
                key = f"robot.start[{i}]"
                raise self.error(key if key in self.lines else "robot.start",
                                 f"{robot.joint_names[i]} = {_fmt(value)} rad is outside its limits "
                                 f"[{_fmt(limits.lower[i])}, {_fmt(limits.upper[i])}] rad")

    def to_config(self, mesh=None) -> "_core.PlannerConfig":
        """The C++ PlannerConfig, SI units. With `mesh` (an fc.Mesh in metres, mesh frame), the surface
        frame is also checked to lie near the part, which catches a frame given in the wrong units."""
        robot = self.robot_model()
        if len(self.robot.start) != robot.dof:
            raise self.error(
                "robot.start", f"expected {robot.dof} joint values for {robot.name}, got {len(self.robot.start)}"
            )
        self._check_start_within_limits(robot)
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
        cfg.allow_uncovered = self.task.allow_uncovered
        cfg.collision = self._collision_options()
        cfg.spray = self.spray.options()
        return cfg

    def _collision_options(self) -> "_core.CollisionOptions":
        c = _core.CollisionOptions()
        c.enabled = self.collision.enabled
        c.clearance = self.collision.clearance
        c.self = self.collision.self
        c.allowed_pairs = [tuple(p) for p in self.collision.allowed_pairs]
        c.urdf_dir = str(self.robot.urdf.parent) if self.robot.urdf is not None else ""
        c.package_dirs = [str(d) for d in self.robot.package_dirs]
        try:
            c.tool_body = self.robot.tool_body.to_core() if self.robot.tool_body is not None else None
        except _core.Error as exc:
            raise self.error("robot.tool_body", str(exc)) from None
        obstacles = []
        for i, body in enumerate(self.obstacles):
            try:
                obstacles.append(body.to_core())
            except _core.Error as exc:
                raise self.error(f"cell.obstacles[{i}]", str(exc)) from None
        c.obstacles = obstacles
        return c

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
                "limits": r.limits.as_dict(),
                "package_dirs": [rel(d) for d in r.package_dirs],
                "tool_body": None if r.tool_body is None else r.tool_body.as_dict(rel),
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
                "allow_uncovered": t.allow_uncovered,
            },
            "feasibility": dataclasses.asdict(self.feasibility),
            "path": dataclasses.asdict(self.path_options),
            "timing": dataclasses.asdict(self.timing),
            "collision": {**dataclasses.asdict(self.collision),
                          "allowed_pairs": [list(p) for p in self.collision.allowed_pairs]},
            "cell": {"obstacles": [b.as_dict(rel) for b in self.obstacles]},
            "spray": {**dataclasses.asdict(self.spray), "overshoot": "auto" if self.spray.overshoot is None else self.spray.overshoot},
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

    def boolean(self, default: bool) -> bool:
        if self.is_null:
            return default
        value = self.value()
        if not isinstance(value, bool):
            raise self.fail(f"expected true or false, got {self.describe()}")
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
        ("mesh", "surface", "robot", "task", "feasibility", "path", "timing", "spray", "collision", "cell", "output",
         "placement"),
        required=("mesh", "surface"),
    )
    base = job_path.parent
    output = sections["output"].string(None)
    spray = _parse_spray(sections["spray"])
    task = _parse_task(sections["task"])
    task, warnings = _spray_spacing(task, spray, sections["task"], source, lines)
    return Job(
        path=job_path,
        source=source,
        mesh=_parse_mesh(sections["mesh"], base),
        surface=_parse_surface(sections["surface"]),
        robot=_parse_robot(sections["robot"], base),
        task=task,
        feasibility=_parse_feasibility(sections["feasibility"]),
        path_options=_parse_path(sections["path"]),
        timing=_parse_timing(sections["timing"]),
        output=(base / output).resolve() if output is not None else (base / "out" / job_path.stem).resolve(),
        collision=_parse_collision(sections["collision"]),
        obstacles=_parse_cell(sections["cell"], base),
        spray=spray,
        warnings=warnings,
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
    keys = node.mapping(("model", "urdf", "base_link", "tip_link", "tool", "start", "limits", "package_dirs", "tool_body"))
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
        limits=_parse_limits(keys["limits"]),
        package_dirs=_parse_dirs(keys["package_dirs"], base),
        tool_body=None if keys["tool_body"].is_null and keys["tool_body"].node is not None
        else _parse_body(keys["tool_body"], base, "tool", DEFAULT_TOOL_BODY),
    )


def _parse_limits(node: _Node) -> LimitsSpec:
    keys = node.mapping(tuple(f"{rate}_scale" for rate in RATES) + RATES)
    values: Dict[str, Any] = {}
    for rate in RATES:
        scale, given = keys[f"{rate}_scale"], keys[rate]
        if not scale.is_null and not given.is_null:
            raise scale.fail(f"give either robot.limits.{rate} or robot.limits.{rate}_scale, not both")
        factor = scale.number(1.0)
        if not 0 < factor <= 1:
            raise scale.fail(f"must be in (0, 1] (a fraction of the model's {rate} limits), got {_fmt(factor)}")
        values[f"{rate}_scale"] = factor
        if not given.is_null:
            listed = given.numbers(None, None, RATE_UNITS[rate])
            for i, value in enumerate(listed):
                if value <= 0:
                    raise JobError(f"{given.source}:{given.lines[f'{given.key}[{i}]']}: {given.key}[{i}]: "
                                   f"must be > 0 {RATE_UNITS[rate]}, got {_fmt(value)}")
            values[rate] = listed
    return LimitsSpec(**values)


def _parse_task(node: _Node) -> TaskSpec:
    keys = node.mapping(("offset", "max_angle_deg", "offset_tolerance", "cell", "pattern", "speed", "allow_uncovered"))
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
        allow_uncovered=keys["allow_uncovered"].boolean(TaskSpec.allow_uncovered),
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
        spacing=keys["spacing"].positive(math.nan, "m"),  # nan: derived from the spray (_spray_spacing)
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


def _parse_spray(node: _Node) -> SpraySpec:
    keys = node.mapping(("profile", "width", "flow", "overshoot", "beta", "aspect"))
    overshoot = keys["overshoot"]
    auto = overshoot.is_null or overshoot.value() == "auto"
    value = None if auto else overshoot.number(0.0, "m")
    if value is not None and value < 0:
        raise overshoot.fail(f"must be >= 0 m or auto (width / 2), got {_fmt(value)}")
    beta = keys["beta"].number(SpraySpec.beta)
    if beta < 1:
        raise keys["beta"].fail(f"must be >= 1 (flux ~ (1 - r^2/R^2)^(beta - 1)), got {_fmt(beta)}")
    flow = keys["flow"].number(SpraySpec.flow, "micrometres * m^2 / s")
    if flow < 0:
        raise keys["flow"].fail(f"must be >= 0 micrometres * m^2 / s, got {_fmt(flow)}")
    return SpraySpec(
        profile=keys["profile"].choice(SpraySpec.profile, SPRAY_PROFILES),
        width=keys["width"].positive(SpraySpec.width, "m"),
        flow=flow,
        overshoot=value,
        beta=beta,
        aspect=keys["aspect"].positive(SpraySpec.aspect),
    )


def _spray_spacing(task: TaskSpec, spray: SpraySpec, task_node: _Node, source: str,
                   lines: Mapping[str, int]) -> Tuple[TaskSpec, Tuple[str, ...]]:
    """The pass spacing: when task.pattern.spacing is not given, the widest one whose predicted coat
    ripple stays within FLAT_COAT_RIPPLE (also for spacings 5 % off it); with square cells a whole
    number of rows, as a raster along a grid axis keeps it, else rounded down to the millimetre, at
    least one cell. A given spacing whose ripple exceeds STRIPE_RIPPLE gives a warning."""
    key = "task.pattern.spacing"
    options = spray.options()
    if math.isnan(task.pattern.spacing):
        du, dv = task.cell
        if du == dv:
            spacing = _core.flat_coat_spacing(options, FLAT_COAT_RIPPLE, du)
        else:
            spacing = max(math.floor(_core.flat_coat_spacing(options, FLAT_COAT_RIPPLE) * 1000) / 1000, min(du, dv))
        task = dataclasses.replace(task, pattern=dataclasses.replace(task.pattern, spacing=spacing))
    ripple = _core.predicted_ripple(options, task.pattern.spacing)
    if ripple <= STRIPE_RIPPLE:
        return task, ()
    line = lines.get(key, lines.get("spray.width", task_node.line))
    flat = _core.flat_coat_spacing(options, FLAT_COAT_RIPPLE)
    return task, (
        f"{source}:{line}: {key}: {_fmt(task.pattern.spacing)} m leaves stripes: predicted coat ripple "
        f"+-{ripple * 100:.0f} % for a {spray.profile} spray {_fmt(spray.width)} m wide "
        f"(+-{FLAT_COAT_RIPPLE * 100:g} % at {flat * 1000:.1f} mm)",
    )


def _parse_dirs(node: _Node, base: Path) -> Tuple[Path, ...]:
    if node.is_null:
        return ()
    if not isinstance(node.node, yaml.SequenceNode):
        raise node.fail(f"expected a list of folders, got {node.describe()}")
    dirs = []
    for i, item in enumerate(node.node.value):
        child = _Node(item, f"{node.key}[{i}]", node.source, item.start_mark.line + 1, node.lines)
        path = (base / child.string("")).resolve()
        if not path.is_dir():
            raise child.fail(f"no such folder (looked for {path})")
        dirs.append(path)
    return tuple(dirs)


BODY_KINDS = ("box", "cylinder", "sphere", "mesh")


def _parse_body(node: _Node, base: Path, name: Optional[str], default: Optional[BodySpec] = None) -> BodySpec:
    """One collision body: exactly one of box: [x, y, z], cylinder: {radius, length}, sphere: {radius},
    mesh: FILE (with units), and an optional pose; `name` given (the tool) or read from the node."""
    if node.is_null and default is not None:
        return default
    keys = node.mapping(("name",) + BODY_KINDS + ("units", "pose"), required=() if name else ("name",))
    body_name = name if name is not None else keys["name"].string(None)
    if name is not None and not keys["name"].is_null:
        raise keys["name"].fail("the tool body is always named 'tool'")
    given = [k for k in BODY_KINDS if not keys[k].is_null]
    if len(given) != 1:
        raise node.fail(f"give exactly one shape of {', '.join(BODY_KINDS)}, got {len(given)}")
    kind = given[0]
    pose = _parse_pose(keys["pose"], Pose(), "m")
    if kind == "mesh":
        return BodySpec(body_name, kind, (), keys["mesh"].file(base, required=True),
                        keys["units"].choice("m", tuple(UNIT_SCALE)), pose)
    if not keys["units"].is_null:
        raise keys["units"].fail("only used with mesh")
    if kind == "box":
        size = keys["box"].numbers(None, 3, "m")
        if min(size) <= 0:
            raise keys["box"].fail(f"side lengths must be > 0 m, got {', '.join(_fmt(x) for x in size)}")
        return BodySpec(body_name, kind, size, None, "m", pose)
    names = ("radius", "length") if kind == "cylinder" else ("radius",)
    dims = keys[kind].mapping(names, required=names)
    size = tuple(dims[k].positive(0.0, "m") for k in names)
    return BodySpec(body_name, kind, size, None, "m", pose)


def _parse_collision(node: _Node) -> CollisionSpec:
    keys = node.mapping(("enabled", "clearance", "self", "allowed_pairs"))
    flags = {}
    for key in ("enabled", "self"):
        value = True if keys[key].is_null else keys[key].value()
        if not isinstance(value, bool):
            raise keys[key].fail(f"expected true or false, got {keys[key].describe()}")
        flags[key] = value
    clearance = keys["clearance"].number(CollisionSpec.clearance, "m")
    if clearance < 0:
        raise keys["clearance"].fail(f"must be >= 0 m, got {_fmt(clearance)}")
    pairs_node = keys["allowed_pairs"]
    pairs = []
    if not pairs_node.is_null:
        if not isinstance(pairs_node.node, yaml.SequenceNode):
            raise pairs_node.fail(f"expected a list of [body, body] pairs, got {pairs_node.describe()}")
        for i, item in enumerate(pairs_node.node.value):
            child = _Node(item, f"{pairs_node.key}[{i}]", node.source, item.start_mark.line + 1, node.lines)
            value = child.value()
            if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, str) for v in value)):
                raise child.fail(f"expected a pair of body or link names [a, b], got {child.describe()}")
            pairs.append((value[0], value[1]))
    return CollisionSpec(enabled=flags["enabled"], clearance=clearance, self=flags["self"], allowed_pairs=tuple(pairs))


def _parse_cell(node: _Node, base: Path) -> Tuple[BodySpec, ...]:
    keys = node.mapping(("obstacles",))
    obstacles = keys["obstacles"]
    if obstacles.is_null:
        return ()
    if not isinstance(obstacles.node, yaml.SequenceNode):
        raise obstacles.fail(f"expected a list of obstacles, got {obstacles.describe()}")
    bodies = []
    for i, item in enumerate(obstacles.node.value):
        child = _Node(item, f"{obstacles.key}[{i}]", node.source, item.start_mark.line + 1, node.lines)
        body = _parse_body(child, base, None)
        if any(b.name == body.name for b in bodies):
            raise child.fail(f"obstacle name '{body.name}' is used twice")
        bodies.append(body)
    return tuple(bodies)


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
