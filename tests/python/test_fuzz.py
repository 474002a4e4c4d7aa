"""Property-based fuzzing of the inputs users control: job files, mesh files, and the bindings.

Every input either works or fails with the project's own error types and a message that names
what is at fault; nothing may crash the interpreter, hang, or leak another exception type.
Example counts are fixed and the search is derandomized so CI is deterministic; the counts and
how to run this file are in docs/reliability.md.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tempfile
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import freecover_cpp as fc


def fuzz_settings(examples: int):
    """Deterministic, bounded, no per-example deadline (CGAL and trimesh timings vary on CI)."""
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        phases=(Phase.explicit, Phase.generate),  # no shrinking: bounded time even when an example fails
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


# Counts, recorded in docs/reliability.md; the whole file runs in about a minute on 2 cores.
JOB_EXAMPLES = 400
JOB_CONFIG_EXAMPLES = 200
MESH_EXAMPLES = 300
VALIDATE_EXAMPLES = 300
MESH_INDEX_EXAMPLES = 150
ROBOT_EXAMPLES = 300
IK_EXAMPLES = 60
UV_GRID_EXAMPLES = 80
PLANNER_CONFIG_EXAMPLES = 300

#: What a rejected call from Python may raise: the project's errors, or pybind11's argument errors.
BINDING_ERRORS = (fc.Error, TypeError, ValueError)

NAN, INF = float("nan"), float("inf")
EDGE_FLOATS = [NAN, INF, -INF, 1e308, -1e308, 1e200, 1e-200, 1e-308, 5e-324, -5e-324, 0.0, -0.0, -1.0, 1e9, -1e9]
edge_floats = st.sampled_from(EDGE_FLOATS)
any_float = st.one_of(edge_floats, st.floats(allow_nan=True, allow_infinity=True), st.floats(-2.0, 2.0))


def workdir() -> Path:
    """A fresh directory for one test's examples (hypothesis reruns a test body many times, so the
    function-scoped tmp_path fixture does not fit)."""
    return Path(tempfile.mkdtemp(prefix="freecover_fuzz_"))


def check_message(exc: BaseException) -> str:
    message = str(exc)
    assert message.strip(), f"{type(exc).__name__} without a message"
    return message


# ---------------------------------------------------------------------------------------------
# The job parser

PLATE_OBJ = "v 0 -150 0\nv 0 150 0\nv 0 150 200\nv 0 -150 200\nf 1 3 2\nf 1 4 3\n"

VALID_JOB = {
    "mesh": {"file": "plate.obj", "units": "mm", "pose": {"xyz": [0.5, 0.0, 0.2], "rpy_deg": [0, 0, 0]}},
    "surface": {"type": "SoT", "frame": {"xyz": [0, -150, 0], "rpy_deg": [0, 0, 0]}, "tool_side": "auto"},
    "robot": {
        "model": "panda",
        "urdf": None,
        "base_link": None,
        "tip_link": None,
        "tool": {"xyz": [0, 0, 0.1], "rpy_deg": [0, 0, 0]},
        "start": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    },
    "task": {
        "offset": 0.1,
        "max_angle_deg": 10,
        "offset_tolerance": 0.0,
        "cell": [0.02, 0.02],
        "pattern": {"kind": "raster", "spacing": 0.04, "direction_deg": "auto", "direction_step_deg": 5},
        "speed": 0.1,
    },
    "feasibility": {"step_deg": 0.5, "seed": 1, "max_jcells_per_pair": 20000, "max_jcells_per_edge": 2000, "variant": "ik_walk"},
    "path": {"roll": "travel_direction", "epsilon": 0.05, "max_smoothing_rounds": 20},
    "timing": {"sample_period": 0.01},
    "output": "out/plate",
}
SECTIONS = tuple(VALID_JOB)
EXTRA_KEYS = ("extra", "mesh_file", "ofset", "Type", "units", "pose", "xyz", "seed", "speeed", "x1")

junk_value = st.one_of(
    edge_floats,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.sampled_from([2**63, 2**64, -(2**63) - 1, 10**30, -1, 0]),
    st.booleans(),
    st.none(),
    st.sampled_from(["", "auto", "nan", "1e3", "0.1 m", "SoR", "panda", "mm", "\0", "a\0b", "../x", "/", "plate.obj", ".."]),
    st.text(max_size=8),
    st.lists(st.one_of(edge_floats, st.integers(-5, 5), st.text(max_size=3)), max_size=8),
    st.dictionaries(st.sampled_from(EXTRA_KEYS), st.integers(-3, 3), max_size=2),
)

# Raw YAML put in place of a value: tags PyYAML's safe constructor refuses or fails on, aliases,
# unclosed flow collections, special numbers and types.
RAW_VALUES = [
    "!!python/name:os.system", "!!python/object/apply:os.getcwd []", "!!int abc", "!!float x", "!!int 0x",
    "!!binary '@@@'", "!!timestamp 2020-13-45", "!!bool maybe", "*nope", "&a [*a]", "{a: 1", "[1, 2",
    "!!set {a, b}", "!!omap [a]", "!!pairs [1]", "1e999", ".nan", "-.inf", "0x1F", "0o17", "1_000", "2001-12-14",
    "~", "!!null ''", "!custom 3", "!!str 3", "!!float '1e400'", "|\n  text", "'unterminated", '"\\xff"',
    '"a\\0b"', "!!int '99999999999999999999999'", "[[[[[[[[[[]]]]]]]]]]", "{? a}", "- 1\n- 2",
]


@st.composite
def mutated_tree(draw, tree, depth=0):
    """`tree` with keys dropped, values replaced by junk, lists resized and unknown keys added."""
    if isinstance(tree, dict):
        out = {}
        for key, value in tree.items():
            action = draw(st.sampled_from(["keep"] * 6 + ["recurse"] * 3 + ["drop", "junk"]))
            if action == "drop":
                continue
            out[key] = draw(junk_value) if action == "junk" else draw(mutated_tree(value, depth + 1)) if action == "recurse" else value
        if draw(st.integers(0, 9)) == 0:
            out[draw(st.sampled_from(EXTRA_KEYS))] = draw(junk_value)
        return out
    if isinstance(tree, list):
        items = list(tree)
        action = draw(st.sampled_from(["keep", "elements", "shorter", "longer"]))
        if action == "elements":
            items = [draw(junk_value) if draw(st.booleans()) else x for x in items]
        elif action == "shorter" and items:
            items = items[: draw(st.integers(0, len(items) - 1))]
        elif action == "longer":
            items = items + draw(st.lists(any_float, min_size=1, max_size=3))
        return items
    return draw(junk_value) if draw(st.integers(0, 2)) == 0 else tree


@st.composite
def job_documents(draw) -> bytes:
    tree = draw(mutated_tree(VALID_JOB))
    style = draw(st.sampled_from(["block", "flow", "mixed"]))
    text = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True, default_flow_style={"block": False, "flow": True, "mixed": None}[style])
    lines = text.splitlines()
    for _ in range(draw(st.integers(0, 2))):
        scalar_lines = [i for i, line in enumerate(lines) if re.match(r"^\s*[A-Za-z_]\w*: \S", line)]
        if not scalar_lines:
            break
        i = draw(st.sampled_from(scalar_lines))
        key = lines[i].split(":", 1)[0]
        lines[i] = f"{key}: {draw(st.sampled_from(RAW_VALUES))}"
    if draw(st.integers(0, 9)) == 0 and lines:  # a tab, a stray bracket or a bad indent somewhere
        i = draw(st.integers(0, len(lines) - 1))
        lines[i] = draw(st.sampled_from(["\t", "  ", "]", "{", "- ", "? ", "%", "@"])) + lines[i]
    data = ("\n".join(lines) + "\n").encode("utf-8")
    encoding = draw(st.sampled_from(["utf-8"] * 12 + ["bom", "latin1", "invalid", "empty"]))
    if encoding == "bom":
        data = b"\xef\xbb\xbf" + data
    elif encoding == "latin1":
        data = data.replace(b"mesh", "m\u00e9sh".encode("latin-1"), 1)  # not valid UTF-8
    elif encoding == "invalid":
        data = data + b"\xff\xfe\x00"
    elif encoding == "empty":
        data = draw(st.sampled_from([b"", b"\n", b"# comment only\n", b"---\n", b"...\n", b"null\n", b"[]\n", b"3\n"]))
    return data


KEY_PATH = re.compile(r"^[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*$")


def check_job_error(error: fc.JobError, path: Path, data: bytes) -> None:
    message = check_message(error)
    assert isinstance(error, fc.InvalidInputError)
    match = re.match(re.escape(str(path)) + r":(\d+): (.*)\Z", message, re.S)
    assert match, f"message does not start with 'file:line: ': {message!r}"
    line, rest = int(match.group(1)), match.group(2)
    assert "\n" not in message, f"message is not one line: {message!r}"
    assert 1 <= line <= max(1, data.count(b"\n") + 1), f"line {line} outside the file: {message!r}"
    if rest.startswith(("YAML syntax error", "the job file is empty", "the job file is not")):
        return  # no key to name: the file is not a YAML mapping at all
    key = rest.split(": ", 1)[0]
    assert KEY_PATH.match(key), f"no key path after the line number: {message!r}"
    assert key.split(".")[0].split("[")[0] in SECTIONS + EXTRA_KEYS, message


def load_job_checked(path: Path, data: bytes):
    """fc.load_job(path): a Job, or None after checking the JobError it raised."""
    try:
        return fc.load_job(path)
    except fc.JobError as error:
        check_job_error(error, path, data)
        return None


@fuzz_settings(JOB_EXAMPLES)
@given(data=job_documents())
def test_load_job_returns_a_job_or_raises_job_error(data):
    directory = workdir()
    (directory / "plate.obj").write_text(PLATE_OBJ)
    path = directory / "job.yaml"
    path.write_bytes(data)
    job = load_job_checked(path, data)
    if job is not None:
        assert isinstance(job, fc.Job)
        assert job.mesh.file.is_file()


@fuzz_settings(JOB_CONFIG_EXAMPLES)
@given(tree=mutated_tree(VALID_JOB))
def test_an_accepted_job_gives_a_config_or_bad_input(tree):
    """What load_job accepts converts to a PlannerConfig, or fails as bad input (CLI exit 2):
    never a TypeError or OverflowError from the bindings (that would be exit 1, internal error)."""
    directory = workdir()
    (directory / "plate.obj").write_text(PLATE_OBJ)
    path = directory / "job.yaml"
    data = yaml.safe_dump(tree, sort_keys=False).encode()
    path.write_bytes(data)
    job = load_job_checked(path, data)
    if job is None:
        return
    try:
        config = job.to_config()
    except fc.JobError as error:
        check_job_error(error, path, data)
        return
    problems = config.validate()
    assert all(isinstance(p, str) and p for p in problems)
    try:
        fc.Planner(config)
    except fc.InvalidInputError as error:
        assert problems, f"Planner refused a config whose validate() is empty: {error}"
    else:
        assert not problems


@pytest.mark.parametrize(
    "value, key",
    [
        ("seed: 36893488147419103232", "feasibility.seed"),  # 2**65: an integer >= 0, but not a uint64
        ("max_jcells_per_pair: 36893488147419103232", "feasibility.max_jcells_per_pair"),
    ],
)
def test_job_numbers_beyond_the_config_types_are_job_errors(tmp_path, value, key):
    (tmp_path / "plate.obj").write_text(PLATE_OBJ)
    text = "mesh: {file: plate.obj, units: mm}\nsurface: {type: SoT, frame: {xyz: [0, -150, 0]}}\nfeasibility:\n  " + value + "\n"
    path = tmp_path / "job.yaml"
    path.write_text(text)
    with pytest.raises(fc.JobError, match=re.escape(f"{path}:4: {key}: ")):
        fc.load_job(path).to_config()


@pytest.mark.parametrize("value", ["seed: !!bool maybe", "!!bool maybe: 1"])  # PyYAML raises KeyError for these
def test_yaml_values_pyyaml_cannot_build_are_job_errors(tmp_path, value):
    (tmp_path / "plate.obj").write_text(PLATE_OBJ)
    text = "mesh: {file: plate.obj, units: mm}\nsurface: {type: SoT, frame: {xyz: [0, -150, 0]}}\nfeasibility:\n  " + value + "\n"
    path = tmp_path / "job.yaml"
    path.write_text(text)
    with pytest.raises(fc.JobError, match=re.escape(f"{path}:4: feasibility") + r"(\.seed)?: cannot read this value"):
        fc.load_job(path)


# ---------------------------------------------------------------------------------------------
# The mesh loader

mesh_coordinate = st.one_of(st.floats(-1.0, 1.0), st.integers(-1000, 1000).map(float), edge_floats)


@st.composite
def raw_meshes(draw):
    n = draw(st.integers(0, 7))
    if draw(st.integers(0, 3)) == 0:  # mostly finite, so that some meshes load
        vertices = draw(st.lists(st.tuples(mesh_coordinate, mesh_coordinate, mesh_coordinate), min_size=n, max_size=n))
    else:
        finite = st.floats(-1.0, 1.0)
        vertices = draw(st.lists(st.tuples(finite, finite, finite), min_size=n, max_size=n))
    index = st.one_of(st.integers(-2, n + 1), st.integers(0, max(n - 1, 0)), st.sampled_from([2**31, 2**31 - 1, -(2**31), 2**40]))
    faces = draw(st.lists(st.tuples(index, index, index), min_size=0, max_size=6))
    return vertices, faces


def number(x: float) -> str:
    return repr(float(x))  # nan, inf, -inf, 1e+300: what the readers see in the wild


def obj_text(vertices, faces, negative: bool) -> str:
    n = len(vertices)
    lines = [f"v {number(x)} {number(y)} {number(z)}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i - n if negative and 0 <= i < n else i + 1) for i in face) for face in faces]
    return "\n".join(lines) + "\n"


def off_text(vertices, faces) -> str:
    lines = ["OFF", f"{len(vertices)} {len(faces)} 0"]
    lines += [f"{number(x)} {number(y)} {number(z)}" for x, y, z in vertices]
    lines += ["3 " + " ".join(map(str, face)) for face in faces]
    return "\n".join(lines) + "\n"


def ply_text(vertices, faces) -> str:
    header = [
        "ply", "format ascii 1.0", f"element vertex {len(vertices)}",
        "property double x", "property double y", "property double z",
        f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header",
    ]
    body = [f"{number(x)} {number(y)} {number(z)}" for x, y, z in vertices]
    body += ["3 " + " ".join(map(str, face)) for face in faces]
    return "\n".join(header + body) + "\n"


def stl_text(vertices, faces) -> str:
    # STL has no indices: each facet repeats its corners (an out-of-range index wraps around).
    lines = ["solid fuzz"]
    for face in faces:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += [f"      vertex {' '.join(number(c) for c in vertices[i % len(vertices)])}" for i in face]
        lines += ["    endloop", "  endfacet"]
    return "\n".join(lines + ["endsolid fuzz"]) + "\n"


@st.composite
def mesh_files(draw):
    vertices, faces = draw(raw_meshes())
    kind = draw(st.sampled_from(["obj", "obj-negative", "off", "ply", "stl", "garbage"]))
    if kind == "garbage":
        extension = draw(st.sampled_from([".obj", ".off", ".ply", ".stl", ".glb"]))
        data = draw(st.one_of(st.binary(max_size=64), st.text(max_size=64).map(lambda s: s.encode())))
        return extension, data
    if kind == "stl" and vertices:
        return ".stl", stl_text(vertices, faces).encode()
    if kind == "stl":
        return ".stl", b"solid empty\nendsolid empty\n"
    if kind == "off":
        return ".off", off_text(vertices, faces).encode()
    if kind == "ply":
        return ".ply", ply_text(vertices, faces).encode()
    return ".obj", obj_text(vertices, faces, kind == "obj-negative").encode()


@fuzz_settings(MESH_EXAMPLES)
@given(file=mesh_files(), units=st.sampled_from(["m", "mm", "in"]))
def test_load_mesh_returns_a_valid_mesh_or_raises_mesh_error(file, units):
    extension, data = file
    path = workdir() / f"part{extension}"
    path.write_bytes(data)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            mesh = fc.load_mesh(path, units=units)
        except fc.MeshError as error:
            assert check_message(error).startswith(str(path)), f"MeshError does not name the file: {error}"
            mesh = None
    for warning in caught:
        assert issubclass(warning.category, fc.MeshWarning), f"{warning.category.__name__}: {warning.message}"
        assert str(warning.message).startswith(str(path))
    if mesh is None:
        return
    assert isinstance(mesh, fc.Mesh)
    assert mesh.vertices.dtype == np.float64 and mesh.vertices.ndim == 2 and mesh.vertices.shape[1] == 3
    assert mesh.faces.dtype == np.int32 and mesh.faces.ndim == 2 and mesh.faces.shape[1] == 3
    assert len(mesh.faces) >= 1
    assert mesh.faces.min() >= 0 and mesh.faces.max() < len(mesh.vertices)
    assert np.isfinite(mesh.vertices).all()
    fc.validate_mesh(mesh.vertices, mesh.faces)  # what load_mesh returns, the core accepts


# ---------------------------------------------------------------------------------------------
# The bindings

DTYPES = [np.float64, np.float32, np.int64, np.int32, np.int8, np.uint32, np.bool_, object, np.complex128]


@st.composite
def arrays(draw, rows=(0, 6), columns=(3,), finite_bias=True):
    """Random arrays: mostly (n, 3), sometimes another shape, any dtype, NaN/huge/tiny entries."""
    shape = draw(st.one_of(
        st.tuples(st.integers(*rows), st.sampled_from(columns)),
        st.tuples(st.integers(0, 4), st.integers(0, 5)),
        st.tuples(st.integers(0, 5)),
        st.tuples(st.integers(0, 2), st.integers(0, 3), st.integers(0, 3)),
        st.just(()),
    ))
    size = int(np.prod(shape)) if shape else 1
    element = st.floats(-1, 1) if finite_bias and draw(st.booleans()) else any_float
    values = np.array(draw(st.lists(element, min_size=size, max_size=size)), dtype=np.float64).reshape(shape)
    dtype = draw(st.sampled_from(DTYPES))
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = values.astype(dtype)
    if dtype is object and size and draw(st.booleans()):
        out.flat[0] = draw(st.sampled_from([None, "x", [1, 2], 1 + 2j]))
    if out.ndim and draw(st.integers(0, 5)) == 0:
        out = np.asfortranarray(out) if out.ndim == 2 else out[::-1]
    if draw(st.integers(0, 7)) == 0:
        return draw(st.sampled_from([None, "abc", 3, [[0.0, 0.0, 0.0]], [[0, 1, 2]], object()]))
    return out


@st.composite
def face_arrays(draw, n):
    """(m, 3) int32 faces, indices in or near range, or any of arrays()."""
    if draw(st.booleans()):
        m = draw(st.integers(0, 5))
        index = st.integers(-2, n + 1) if draw(st.booleans()) else st.integers(0, max(n - 1, 0))
        dtype = draw(st.sampled_from([np.int32] * 4 + [np.int64, np.uint8, np.float64]))
        faces = np.array(draw(st.lists(st.tuples(index, index, index), min_size=m, max_size=m)), dtype=np.int64)
        with np.errstate(all="ignore"):
            return faces.astype(dtype).reshape(m, 3)  # a negative index wraps around in uint8
    return draw(arrays())


def call(function, *args, **kwargs):
    """function(*args): the result, or None after checking that the error is an allowed one."""
    try:
        return function(*args, **kwargs)
    except BINDING_ERRORS as error:
        check_message(error)
        return None


@fuzz_settings(VALIDATE_EXAMPLES)
@given(st.data())
def test_validate_mesh_accepts_or_raises_cleanly(data):
    vertices = data.draw(arrays())
    n = len(vertices) if isinstance(vertices, np.ndarray) and vertices.ndim else 0
    faces = data.draw(face_arrays(n))
    try:
        fc.validate_mesh(vertices, faces)
    except BINDING_ERRORS as error:
        check_message(error)
    else:  # accepted: it really is a valid mesh
        v, f = np.asarray(vertices, dtype=float), np.asarray(faces)
        assert f.dtype == np.int32 and np.isfinite(v).all() and len(f) and f.min() >= 0 and f.max() < len(v)


# A valid patch of a cylinder (radius 0.1 m, axis z, phi in [-60, 60] deg, z in [0, 0.1]): an SoR
# and SoT part whose C_0 the identity frame finds.
def cylinder_patch(rings=3, segments=8):
    phi = np.radians(np.linspace(-60, 60, segments + 1))
    z = np.linspace(0.0, 0.1, rings + 1)
    vertices = np.array([[0.1 * np.cos(p), 0.1 * np.sin(p), h] for h in z for p in phi])
    faces = []
    for r in range(rings):
        for s in range(segments):
            a, b = r * (segments + 1) + s, r * (segments + 1) + s + 1
            c, d = a + segments + 1, b + segments + 1
            faces += [(a, b, d), (a, d, c)]
    return vertices, np.array(faces, dtype=np.int32)


PATCH_VERTICES, PATCH_FACES = cylinder_patch()
point3 = st.one_of(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3), st.lists(any_float, min_size=0, max_size=4))


@fuzz_settings(MESH_INDEX_EXAMPLES)
@given(st.data())
def test_mesh_index_builds_and_queries_or_raises_cleanly(data):
    if data.draw(st.booleans()):
        vertices, faces = PATCH_VERTICES.copy(), PATCH_FACES.copy()
        if data.draw(st.booleans()):
            vertices[data.draw(st.integers(0, len(vertices) - 1)), data.draw(st.integers(0, 2))] = data.draw(any_float)
    else:
        vertices = data.draw(arrays())
        faces = data.draw(face_arrays(len(vertices) if isinstance(vertices, np.ndarray) and vertices.ndim else 0))
    index = call(fc.MeshIndex, vertices, faces)
    if index is None:
        return
    assert index.num_faces == len(faces) and np.isfinite(index.area)
    for _ in range(3):
        call(index.first_hit, data.draw(point3), data.draw(point3), data.draw(st.one_of(st.just(INF), any_float)))
        hit = call(index.closest_point, data.draw(point3))
        if hit is not None:
            assert 0 <= hit.face < index.num_faces
        face = data.draw(st.one_of(st.integers(-2, index.num_faces + 1), st.sampled_from([2**31, -(2**31) - 1, 2**63])))
        call(index.face_normal, face)
        call(index.barycentric, face, data.draw(point3))
    assert index.vertices.shape == (len(vertices), 3)


PANDA = fc.RobotModel.builtin("panda")
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
joint_vectors = st.one_of(
    st.lists(st.floats(-3.0, 3.0), min_size=7, max_size=7).map(np.array),
    arrays(rows=(7, 7), columns=(1, 7)),
    st.lists(any_float, min_size=0, max_size=9),
)


@fuzz_settings(ROBOT_EXAMPLES)
@given(q=joint_vectors)
def test_robot_fk_and_jacobian_succeed_or_raise_cleanly(q):
    t = call(PANDA.fk, q)
    if t is not None:
        assert t.shape == (4, 4) and np.isfinite(t).all()
    j = call(PANDA.jacobian, q)
    if j is not None:
        assert j.shape == (6, 7) and np.isfinite(j).all()
    call(PANDA.within_limits, q)
    call(PANDA.joint_frames, q)


def transforms():
    """4x4 transforms: valid ones, perturbed ones, wrong shapes and dtypes, NaN."""
    def rotation_z(angle, xyz):
        c, s = math.cos(angle), math.sin(angle)
        t = np.eye(4)
        t[:2, :2] = [[c, -s], [s, c]]
        t[:3, 3] = xyz
        return t

    valid = st.builds(rotation_z, st.floats(-math.pi, math.pi), st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3))

    @st.composite
    def perturbed(draw):
        t = draw(valid)
        t[draw(st.integers(0, 3)), draw(st.integers(0, 3))] = draw(any_float)
        return t

    return st.one_of(valid, perturbed(), arrays(rows=(4, 4), columns=(4, 3)), st.none())


@fuzz_settings(IK_EXAMPLES)
@given(
    target=transforms(),
    seed=st.one_of(st.just(READY), joint_vectors),
    mode=st.sampled_from(["full", "free_tool_z", "tool_z_cone", "", "FULL"]),
    cone=st.one_of(st.floats(0, 1), edge_floats),
    tool=transforms(),
    iterations=st.one_of(st.integers(-2, 30), st.sampled_from([2**31, -(2**31) - 1])),
    tolerance=st.one_of(st.just(1e-6), edge_floats),
)
def test_robot_ik_succeeds_or_raises_cleanly(target, seed, mode, cone, tool, iterations, tolerance):
    if isinstance(target, np.ndarray) and target.shape == (4, 4) and target.dtype == np.float64:
        target = target.copy()
        target[:3, 3] += [0.4, 0.0, 0.4]  # most valid targets within reach
    r = call(PANDA.ik, target, seed, mode=mode, cone_angle=cone, tool=tool, max_iterations=iterations,
             position_tolerance=tolerance, orientation_tolerance=tolerance)
    if r is not None:
        assert isinstance(r.success, bool) and r.q.shape == (7,)
        assert r.success or r.reason


@fuzz_settings(UV_GRID_EXAMPLES)
@given(
    surface=st.one_of(st.sampled_from(["SoT", "SoR", "SoTR", "sor", "", "SoX"]), st.sampled_from(list(fc.SurfaceType.__members__.values()))),
    frame=transforms(),
    cell=st.one_of(
        st.tuples(st.floats(5e-3, 0.1), st.floats(5e-3, 0.1)),
        st.tuples(edge_floats, st.floats(5e-3, 0.1)),
        st.tuples(st.floats(5e-3, 0.1), edge_floats),
    ),
    normal_sign=st.one_of(st.sampled_from([1, -1]), st.integers(-3, 3)),
    as_index=st.booleans(),
)
def test_build_uv_grid_succeeds_or_raises_cleanly(surface, frame, cell, normal_sign, as_index):
    mesh = fc.MeshIndex(PATCH_VERTICES, PATCH_FACES) if as_index else fc.Mesh(PATCH_VERTICES, PATCH_FACES)
    grid = call(fc.build_uv_grid, mesh, surface, frame=frame, cell=cell, normal_sign=normal_sign)
    if grid is None:
        return
    assert len(grid) == grid.size and grid.du == cell[0] and grid.dv == cell[1]
    assert np.isfinite(grid.points).all() and np.isfinite(grid.normals).all()
    for index in (-1, 0, len(grid) - 1, len(grid), 2**31 - 1):
        call(grid.neighbours, index)
    for uv in ([NAN, NAN], [INF, -INF], [1e300, 1e300], [0.0, 0.0], [-1e-300, 0.0]):
        assert call(grid.cell_at, uv) in (None, -1) or 0 <= grid.cell_at(uv) < len(grid)
        call(grid.surface_at, uv)
    for face in (-1, 0, len(PATCH_FACES), 2**31 - 1):
        call(grid.uv_of, face, [1 / 3, 1 / 3, 1 / 3])
    call(grid.index, -(2**31), 2**31 - 1)


def test_build_uv_grid_refuses_argument_types_with_type_error():
    """A surface type or frame of the wrong type is a TypeError (or fc.Error), like every other
    argument: not a bare RuntimeError from a failed pybind11 cast."""
    mesh = fc.Mesh(PATCH_VERTICES, PATCH_FACES)
    for kwargs in ({"type": 3}, {"type": None}, {"type": "SoR", "frame": "identity"}, {"type": "SoR", "frame": [[1, 2], [3]]}):
        with pytest.raises(BINDING_ERRORS):
            fc.build_uv_grid(mesh, **kwargs)


def test_mesh_like_faces_are_not_narrowed_silently():
    """build_uv_grid takes any object with .vertices and .faces: an int64 index beyond int32 must
    be reported, not wrapped around to a valid vertex (validate_mesh refuses non-int32 faces)."""

    class MeshLike:
        vertices = PATCH_VERTICES
        faces = PATCH_FACES.astype(np.int64)

    MeshLike.faces = MeshLike.faces.copy()
    MeshLike.faces[0, 0] += 2**32  # int32(2**32 + i) == i
    with pytest.raises(fc.Error, match="face 0"):
        fc.build_uv_grid(MeshLike(), "SoR")


config_value = st.one_of(edge_floats, st.floats(allow_nan=True, allow_infinity=True), st.integers(-(2**65), 2**65),
                         st.sampled_from(["x", "auto", None, True, [1.0], np.float32(1.0), np.int64(3)]))
CONFIG_FIELDS = [
    "task.offset", "task.max_angle", "task.offset_tolerance", "du", "dv", "speed", "pattern.spacing",
    "pattern.direction", "pattern.direction_step", "pattern.kind", "feasibility.step", "feasibility.seed",
    "feasibility.max_jcells_per_pair", "feasibility.max_jcells_per_edge", "feasibility.variant", "feasibility.eight_neighbours", "path.epsilon",
    "path.max_smoothing_rounds", "path.max_joint_step", "path.smoothing_window", "path.roll",
    "timing.sample_period", "start", "tool", "mesh_pose", "surface_frame", "surface_type", "tool_side", "robot",
]
field_values = st.one_of(config_value, transforms(), joint_vectors, st.sampled_from(["SoR", "flip", "spiral", "paper", "minimal_change"]))


def assign(config, dotted: str, value) -> None:
    *parents, name = dotted.split(".")
    target = config
    for parent in parents:
        target = getattr(target, parent)
    setattr(target, name, value)
    for parent in reversed(parents[:1]):  # the sub-structs are returned by value: write them back
        setattr(config, parent, target)


@fuzz_settings(PLANNER_CONFIG_EXAMPLES)
@given(changes=st.lists(st.tuples(st.sampled_from(CONFIG_FIELDS), field_values), min_size=1, max_size=4))
def test_planner_accepts_a_config_or_raises_invalid_input(changes):
    config = fc.PlannerConfig()
    config.start = READY
    for dotted, value in changes:
        call(assign, config, dotted, value)
    problems = config.validate()
    try:
        planner = fc.Planner(config)
    except fc.InvalidInputError as error:
        assert problems and all(p in str(error) for p in problems), f"{error} vs {problems}"
        return
    assert not problems
    # What the planner accepts must be usable by every stage: the documented ranges of the
    # fields that only a later stage reads (path_planner.hpp) hold too.
    path = planner.config.path
    assert path.smoothing_window >= 1, "Planner accepted path.smoothing_window < 1 (plan_path refuses it after feasibility)"
    assert path.max_joint_step > 0 and math.isfinite(path.max_joint_step), "Planner accepted path.max_joint_step <= 0 or non-finite"


# ---------------------------------------------------------------------------------------------
# The riskiest calls once more in a child interpreter: a segfault there fails this test instead
# of killing the test run.

RISKY_CALLS = textwrap.dedent(
    """
    import warnings, numpy as np, freecover_cpp as fc
    warnings.simplefilter("ignore")
    nan = float("nan")
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2]], dtype=np.int32)
    calls = [
        lambda: fc.validate_mesh(np.empty((0, 3)), np.empty((0, 3), np.int32)),
        lambda: fc.validate_mesh(v, np.array([[0, 1, 2**31 - 1]], np.int32)),
        lambda: fc.validate_mesh(v, np.array([[-(2**31), 1, 2]], np.int32)),
        lambda: fc.validate_mesh(np.full((3, 3), nan), f),
        lambda: fc.validate_mesh(v.astype(object), f),
        lambda: fc.validate_mesh(v[:, :2], f),
        lambda: fc.MeshIndex(v, np.array([[0, 1, 7]], np.int32)),
        lambda: fc.MeshIndex(v, f).face_normal(2**31 - 1),
        lambda: fc.MeshIndex(v, f).barycentric(-1, [0, 0, 0]),
        lambda: fc.MeshIndex(v, f).first_hit([nan] * 3, [0, 0, 1]),
        lambda: fc.MeshIndex(v, f).first_hit([0, 0, 1], [0, 0, 0]),
        lambda: fc.MeshIndex(v, f).closest_point([1e308, -1e308, nan]),
        lambda: fc.RobotModel.builtin("panda").fk(np.empty(0)),
        lambda: fc.RobotModel.builtin("panda").jacobian(np.full(7, 1e308)),
        lambda: fc.RobotModel.builtin("panda").ik(np.full((4, 4), nan), np.zeros(7)),
        lambda: fc.RobotModel.builtin("panda").ik(np.eye(4), np.zeros(7), max_iterations=0),
        lambda: fc.build_uv_grid(fc.Mesh(v, f), "SoT", cell=(1e-300, 1e-300)),
        lambda: fc.build_uv_grid(fc.Mesh(v, f), "SoR", frame=np.full((4, 4), nan)),
        lambda: fc.Planner(fc.PlannerConfig()),
    ]
    for call in calls:
        try:
            call()
        except (fc.Error, TypeError, ValueError):
            pass
    print("survived", len(calls))
    """
)


def test_risky_calls_do_not_crash_the_interpreter():
    process = subprocess.run([sys.executable, "-c", RISKY_CALLS], capture_output=True, text=True, timeout=120)
    assert process.returncode == 0, f"exit {process.returncode}\n{process.stdout}\n{process.stderr}"
    assert process.stdout.startswith("survived")
