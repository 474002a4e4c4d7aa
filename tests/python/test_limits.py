"""robot.limits and URDF errors through job.yaml and the command line: per-joint lists and scale
factors reach the planner's RobotModel, a URDF arm gets default accelerations and jerks (warned once),
the timed trajectory keeps them, and every bad URDF or limit is one stderr line with exit 2."""

from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp.examples import example_job
from freecover_cpp.job import JobError, dump_job, load_job

from conftest import PLATE_JOB, one_error_line

THIRD_PARTY = Path(__file__).resolve().parents[1] / "data" / "robots" / "panda_third_party.urdf"
READY = "[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]"


def urdf_job(folder: Path, urdf_text: str, extra: str = "", tip: str = "panda_link8") -> Path:
    """The plate job with the robot from `urdf_text` (written as arm.urdf)."""
    (folder / "arm.urdf").write_text(urdf_text)
    job = folder / "job.yaml"
    job.write_text(PLATE_JOB + f"robot:\n  urdf: arm.urdf\n  base_link: panda_link0\n  tip_link: {tip}\n"
                   f"  start: {READY}\n" + extra)
    return job


def builtin_limits_job(folder: Path, limits: str) -> Path:
    (folder / "plate.obj").write_text("v 0 -150 0\nv 0 150 0\nv 0 150 200\nv 0 -150 200\nf 1 3 2\nf 1 4 3\n")
    job = folder / "job.yaml"
    job.write_text(PLATE_JOB + "robot:\n  limits:\n" + limits)
    return job


# --- job.yaml: robot.limits ------------------------------------------------------------------


def test_scales_and_lists_reach_the_planner_robot(plate_job, tmp_path):
    builtin = fc.RobotModel.builtin("panda").limits
    job = load_job(builtin_limits_job(tmp_path, "    velocity_scale: 0.5\n    jerk: [100, 100, 100, 100, 100, 100, 100]\n"))
    robot = job.to_config().robot
    np.testing.assert_allclose(robot.limits.velocity, 0.5 * np.asarray(builtin.velocity))
    np.testing.assert_allclose(robot.limits.acceleration, builtin.acceleration)
    np.testing.assert_allclose(robot.limits.jerk, 100.0)
    # The resolved job writes them back and reads to the same limits.
    dump_job(job.resolved(tmp_path), tmp_path / "again.yaml")
    again = load_job(tmp_path / "again.yaml").to_config().robot
    np.testing.assert_array_equal(again.limits.velocity, robot.limits.velocity)
    np.testing.assert_array_equal(again.limits.jerk, robot.limits.jerk)


def test_planner_config_file_keeps_the_replaced_limits(tmp_path):
    config = load_job(builtin_limits_job(tmp_path, "    acceleration_scale: 0.3\n")).to_config()
    path = tmp_path / "planner_config.txt"
    config.save(str(path))
    again = fc.PlannerConfig.load(str(path))
    np.testing.assert_array_equal(again.robot.limits.acceleration, config.robot.limits.acceleration)
    np.testing.assert_allclose(again.robot.limits.acceleration, 0.3 * np.array([15, 7.5, 10, 12.5, 15, 20, 20]))


@pytest.mark.parametrize(
    "limits, expected",
    [
        ("    velocity_scale: 1.5\n", r"job.yaml:15: robot.limits.velocity_scale: must be in \(0, 1\]"),
        ("    jerk_scale: 0\n", r"job.yaml:15: robot.limits.jerk_scale: must be in \(0, 1\]"),
        ("    velocity: [1, 1, 1]\n", r"job.yaml:15: robot.limits.velocity: expected 7 values \(rad/s, one per joint of panda: panda_joint1"),
        ("    acceleration:\n      - 5\n      - -1\n", r"job.yaml:17: robot.limits.acceleration\[1\]: must be > 0 rad/s\^2, got -1"),
        ("    velocity: [1, 1, 1, 3, 1, 1, 1]\n",
         r"job.yaml:15: robot.limits.velocity\[3\]: 3 rad/s is above panda_joint4's limit 2.175 rad/s of the robot model"),
        ("    velocity: [1, 1, 1, 1, 1, 1, 1]\n    velocity_scale: 0.5\n",
         r"job.yaml:16: robot.limits.velocity_scale: give either robot.limits.velocity or robot.limits.velocity_scale"),
        ("    speed_scale: 0.5\n", r"job.yaml:15: robot.limits.speed_scale: unknown key"),
    ],
)
def test_bad_limits_name_the_key_and_line(tmp_path, limits, expected):
    job = builtin_limits_job(tmp_path, limits)
    with pytest.raises(JobError) as info:
        load_job(job).to_config()
    assert re.search(expected, str(info.value)), str(info.value)


def test_start_outside_limits_names_the_job_line_and_index(plate_job, tmp_path):
    plate_job.write_text(PLATE_JOB + "robot:\n  start:\n    - 0.0\n    - -0.785\n    - 0.0\n    - 0.1\n"
                         "    - 0.0\n    - 1.571\n    - 0.785\n")
    with pytest.raises(JobError, match=r"job.yaml:18: robot.start\[3\]: panda_joint4 = 0.1 rad is outside its "
                                       r"limits \[-3.0718, -0.0698\] rad"):
        load_job(plate_job).to_config()


# --- URDF arms: default rates, warned once, kept by the timed trajectory ---------------------


def test_third_party_urdf_gets_default_rates_warned_once_and_kept_on_every_sample(run_cli, tmp_path):
    example = example_job("cone")
    shutil.copy(example.parent / "cone.stl", tmp_path / "cone.stl")
    shutil.copy(THIRD_PARTY, tmp_path / "arm.urdf")
    job = tmp_path / "job.yaml"
    job.write_text(example.read_text().replace(
        "  model: panda\n", f"  urdf: arm.urdf\n  base_link: panda_link0\n  tip_link: panda_link8\n  start: {READY}\n")
        # Its coarse collision cylinders overlap between the wrist links in every posture (an SRDF would
        # allow those pairs); the limits are what this test is about.
        + "collision: {self: false}\n")
    process = run_cli("run", job, "--out", tmp_path / "out", "--quiet", cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    warnings = [line for line in process.stderr.splitlines() if "warning" in line and "robot.limits" in line]
    assert len(warnings) == 2, process.stderr
    assert "no acceleration limit in the URDF for panda_joint1" in warnings[0]
    assert "no jerk limit in the URDF" in warnings[1]
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["robot"]["limit_warnings"] == [w.split("robot.limits: ", 1)[1] for w in warnings]
    velocity = np.array(report["robot"]["limits"]["velocity"])
    acceleration = np.array(report["robot"]["limits"]["acceleration"])
    jerk = np.array(report["robot"]["limits"]["jerk"])
    np.testing.assert_allclose(acceleration, fc.DEFAULT_ACCELERATION_PER_VELOCITY * velocity)
    np.testing.assert_allclose(jerk, fc.DEFAULT_JERK_PER_ACCELERATION * acceleration)

    with open(tmp_path / "out" / "trajectory.csv") as f:
        table = list(csv.reader(f))
    rows = np.array([[float(x) for x in row] for row in table[1:]])
    t, dq = rows[:, table[0].index("t")], rows[:, [table[0].index(f"dq{j}") for j in range(1, 8)]]
    period = np.median(np.diff(t))
    inside = np.abs(np.diff(t) - period) < 1e-9  # equal spacing (the last sample may be closer)
    ddq = np.diff(dq, axis=0) / np.diff(t)[:, None]  # a difference quotient never exceeds the peak
    jerk_samples = np.diff(dq, 2, axis=0)[inside[1:] & inside[:-1]] / period**2
    assert np.all(np.abs(dq).max(axis=0) <= velocity * (1 + 1e-9))
    assert np.all(np.abs(ddq).max(axis=0) <= acceleration * (1 + 1e-6))
    assert np.all(np.abs(jerk_samples).max(axis=0) <= jerk * (1 + 1e-6))


def test_job_lists_replace_the_defaults_and_silence_the_warning(run_cli, tmp_path):
    job = urdf_job(tmp_path, THIRD_PARTY.read_text(), "  limits:\n    acceleration: [15, 7.5, 10, 12.5, 15, 20, 20]\n"
                   "    jerk: [7500, 3750, 5000, 6250, 7500, 10000, 10000]\n")
    (tmp_path / "plate.obj").write_text("v 0 -150 0\nv 0 150 0\nv 0 150 200\nv 0 -150 200\nf 1 3 2\nf 1 4 3\n")
    process = run_cli("check", job, cwd=tmp_path)
    assert process.returncode == 0, process.stderr
    assert "robot.limits" not in process.stdout + process.stderr  # (a coat stripe warning may remain)
    robot = load_job(job).to_config().robot
    assert robot.limits.jerk[1] == 3750 and robot.limit_warnings == []


# --- URDF errors: one line, exit 2 -----------------------------------------------------------


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


JOINT1_LIMIT = '<limit effort="87" lower="-2.8973" upper="2.8973" velocity="2.175"/>'
URDF_CASES = {
    "joint without limits": (lambda u: _edit(u, JOINT1_LIMIT, ""), r"\[panda_joint1\] is of type REVOLUTE but it does not specify limits"),
    "continuous without velocity": (
        lambda u: _edit(_edit(u, 'name="panda_joint7" type="revolute"', 'name="panda_joint7" type="continuous"'),
                        '<limit effort="12" lower="-2.8973" upper="2.8973" velocity="2.61"/>\n    <dynamics damping="0.0" friction="0.0"/>\n  </joint>\n  <link name="panda_link7">',
                        '<dynamics damping="0.0" friction="0.0"/>\n  </joint>\n  <link name="panda_link7">'),
        r"joint 'panda_joint7' \(continuous\) has no <limit>"),
    "not XML": (lambda u: "robot: panda\n", r"this is not XML: it starts with 'robot: panda"),
    "truncated XML": (lambda u: u[: len(u) // 2], r"URDF is invalid: .*truncated\?"),
    "duplicate link": (lambda u: _edit(u, '<link name="panda_link3">', '<link name="panda_link2"/>\n  <link name="panda_link3">'),
                       r"link 'panda_link2' is not unique"),
    "two roots": (lambda u: _edit(u, "</robot>", '<link name="stray"/></robot>'), r"Two root links found: \[panda_link0\] and \[stray\]"),
    "xacro number": (lambda u: _edit(u, 'xyz="0 0 0.333"', 'xyz="0 0 ${d1}"'),
                     r"line \d+ \(joint 'panda_joint1'\): '\$\{d1\}' looks like an unexpanded xacro: run xacro first"),
    "xacro name": (lambda u: u.replace('"panda_link8"', '"${prefix}panda_link8"'),
                   r"\((joint 'panda_joint8'|link '\$\{prefix\}panda_link8')\): '\$\{prefix\}' looks like an unexpanded xacro"),
    "xacro include": (lambda u: _edit(u, "</robot>", '<xacro:include filename="hand.xacro"/>\n</robot>'),
                      r"'<xacro:include filename=\"hand.xacro\"/>' looks like an unexpanded xacro: run xacro first"),
}


@pytest.mark.parametrize("case", sorted(URDF_CASES))
def test_urdf_errors_are_one_line_naming_the_file(run_cli, tmp_path, case):
    edit, expected = URDF_CASES[case]
    job = urdf_job(tmp_path, edit(THIRD_PARTY.read_text()))
    (tmp_path / "plate.obj").write_text("v 0 -150 0\nv 0 150 0\nv 0 150 200\nv 0 -150 200\nf 1 3 2\nf 1 4 3\n")
    line = one_error_line(run_cli("check", job, cwd=tmp_path))
    assert re.search(r"job.yaml:\d+: robot.urdf: URDF file '.*arm.urdf': ", line), line
    assert re.search(expected, line), line


def test_unknown_tip_link_lists_the_nearest_names(run_cli, tmp_path):
    job = urdf_job(tmp_path, THIRD_PARTY.read_text(), tip="panda_flange")
    (tmp_path / "plate.obj").write_text("v 0 -150 0\nv 0 150 0\nv 0 150 200\nv 0 -150 200\nf 1 3 2\nf 1 4 3\n")
    line = one_error_line(run_cli("check", job, cwd=tmp_path))
    assert re.search(r"has no link named 'panda_flange' \(tip_link\); nearest: panda_\w+, panda_\w+, panda_\w+$", line), line
