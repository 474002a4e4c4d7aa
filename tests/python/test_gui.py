"""The operator interface: curve C_0 checks, the edited job, the server driven through its API, and
the page itself in headless Chromium (Debian's chromium; the test fails, not skips, without it)."""

from __future__ import annotations

import json
import shutil
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

import freecover_cpp as fc
from freecover_cpp.examples import example_job
from freecover_cpp.gui import browser, start
from freecover_cpp.gui.curve_check import diagnose_c0
from freecover_cpp.gui.session import Session, plan_inputs
from freecover_cpp.job import load_job
from freecover_cpp.outputs import write_json

# Under pytest-xdist (scripts/test.sh) one worker runs this file:
# one browser-interface server for all its tests.
pytestmark = pytest.mark.xdist_group("test_gui")

# --- curve C_0 diagnosis (geometry only) -----------------------------------------------------------


def open_tube(radius: float = 0.1, height: float = 0.3, around: int = 48, levels: int = 6) -> trimesh.Trimesh:
    """A cylinder without caps about the z axis, from z = 0 to height."""
    phi = np.linspace(0, 2 * np.pi, around, endpoint=False)
    z = np.linspace(0, height, levels)
    vertices = np.array([(radius * np.cos(p), radius * np.sin(p), h) for h in z for p in phi])
    faces = []
    for i in range(levels - 1):
        for j in range(around):
            a, b = i * around + j, i * around + (j + 1) % around
            faces += [(a, b, b + around), (a, b + around, a + around)]
    return trimesh.Trimesh(vertices, np.array(faces), process=False)


def test_a_generatrix_of_a_surface_of_rotation_looks_right():
    generatrix = np.array([[0.1, 0, z] for z in np.linspace(0, 0.3, 6)])
    diagnosis = diagnose_c0(open_tube(), "SoR", np.eye(4), generatrix)
    assert diagnosis.length == pytest.approx(0.3)
    assert diagnosis.section_length == pytest.approx(0.3, rel=1e-6)  # only the +x half-plane counts
    assert diagnosis.warnings == []


def test_a_short_piece_of_the_section_is_flagged_short_and_broken():
    piece = np.array([[0.1, 0, 0.0], [0.1, 0, 0.02]])
    warnings = diagnose_c0(open_tube(), "SoR", np.eye(4), piece).warnings
    assert any("too short" in w and "20 mm" in w for w in warnings), warnings
    assert any("broken" in w for w in warnings), warnings


def test_an_empty_curve_says_the_plane_misses_the_part():
    frame = np.eye(4)
    frame[2, 3] = 1.0  # the xy-plane of S_f above the tube
    warnings = diagnose_c0(open_tube(), "SoT", frame, np.zeros((0, 3))).warnings
    assert len(warnings) == 1 and "misses the mesh" in warnings[0]


def test_one_of_two_pieces_of_a_section_is_broken():
    def plate(x0: float) -> trimesh.Trimesh:
        return trimesh.Trimesh([[x0, 0, 0], [x0 + 0.2, 0, 0], [x0 + 0.2, 0, 0.3], [x0, 0, 0.3]], [[0, 1, 2], [0, 2, 3]])

    two_plates = trimesh.util.concatenate([plate(0.0), plate(0.21)])
    frame = np.eye(4)
    frame[2, 3] = 0.1
    diagnosis = diagnose_c0(two_plates, "SoT", frame, np.array([[0.0, 0, 0.1], [0.2, 0, 0.1]]))
    assert diagnosis.section_length == pytest.approx(0.4)
    assert any("broken" in w and "50%" in w for w in diagnosis.warnings), diagnosis.warnings


# --- the edited job -----------------------------------------------------------------------------------


def test_a_saved_job_loads_back_to_the_edited_job(tmp_path: Path):
    session = Session(example_job("curvy"))
    session.set("task.offset", 0.12)
    session.set("surface.frame.xyz.2", 0.05)
    session.set("task.pattern.direction_deg", 90.0)
    saved = session.save(tmp_path / "edited.yaml")
    loaded = load_job(tmp_path / "edited.yaml")
    assert plan_inputs(loaded) == plan_inputs(session.job()) == plan_inputs(saved)
    assert loaded.task.offset == 0.12 and loaded.surface.frame.xyz == (0.0, -0.2, 0.05)
    assert loaded.task.pattern.direction_deg == 90.0
    assert loaded.mesh.file == load_job(example_job("curvy")).mesh.file
    assert loaded.output == tmp_path / "out" / "edited"  # run's default next to the saved file


def test_a_bad_value_is_reported_by_its_key():
    session = Session(example_job("curvy"))
    session.set("task.offset", -0.1)
    with pytest.raises(fc.InvalidInputError, match=r"^task\.offset: must be > 0"):
        session.job()
    with pytest.raises(KeyError, match="task.ofset"):
        session.set("task.ofset", 0.1)


# --- the server, driven through its API -------------------------------------------------------------


@pytest.fixture(scope="module")
def gui():
    # The example's own job (10 mm cells) plans feasibly in a few seconds; coarser cells are no
    # faster to trust: at 20 mm the wavy wall's reachable cells split into two components.
    server = start(None, port=0, example="curvy")
    yield server
    server.stop()


def test_curve_c0_follows_the_surface_frame(gui):
    gui.set_surface_frame((0.0, -0.2, 0.05), (0.0, 0.0, 0.0))
    low = gui.curve_c0()
    gui.set_surface_frame((0.0, -0.2, 0.20), (0.0, 0.0, 0.0))
    high = gui.curve_c0()
    assert len(low) > 2 and len(high) > 2
    # The SoT section of the wavy wall lies in the xy-plane of S_f and spans the wall (0.4 m long, wavy).
    assert np.allclose(low[:, 2], 0.05, atol=1e-9) and np.allclose(high[:, 2], 0.20, atol=1e-9)
    assert gui.curve_diagnosis().length > 0.4
    assert gui.curve_diagnosis().warnings == []
    assert "Curve C_0" in gui._curve_text.content

    gui.set_surface_frame((0.0, -0.2, 0.5), (0.0, 0.0, 0.0))  # above the 0.3 m wall: Fig. 4(b) at its worst
    assert len(gui.curve_c0()) == 0
    assert "misses the mesh" in gui._curve_text.content
    gui.set_surface_frame((0.0, -0.2, 0.0), (0.0, 0.0, 0.0))  # the example's own placement


def test_suggest_moves_the_surface_frame_sliders_to_the_best_fit(gui):
    fits = gui.suggest_frame()
    best = fits[0]
    assert gui.session.get("surface.type") == best.type
    assert gui.session.get("mesh.units") == "m"  # the curvy example: slider xyz = metres
    xyz = [gui._widgets[f"surface.frame.xyz.{i}"].value for i in range(3)]
    rpy = [gui._widgets[f"surface.frame.rpy_deg.{i}"].value for i in range(3)]
    assert np.allclose(xyz, best.frame[:3, 3], atol=1e-3)
    assert np.allclose(rpy, best.rpy_deg(), atol=1e-3)
    assert len(gui.curve_c0()) > 2  # the suggested S_f cuts the part
    gui.set_value("surface.type", "SoT")  # back to the example's own job for the other tests
    gui.set_surface_frame((0.0, -0.2, 0.0), (0.0, 0.0, 0.0))


def test_a_bad_value_is_a_message_and_the_server_lives_on(gui):
    gui.set_value("task.offset", -0.1)
    with pytest.raises(fc.InvalidInputError):
        gui.generate_grid()
    assert "task.offset" in gui.status()
    with urllib.request.urlopen(gui.url, timeout=10) as page:
        assert page.status == 200
    gui.set_value("task.offset", 0.10)
    assert gui.generate_grid().startswith("Grid:")


def test_save_job_then_run_gives_the_report_the_interface_showed(gui, tmp_path: Path, run_cli):
    message = gui.plan_path()
    shown = gui.last_report()
    assert shown is not None and shown["grid"]["cells"] > 0, message
    saved = gui.save_job(tmp_path / "edited.yaml")
    shown = gui.last_report()  # the same plan, now filed under the saved job

    done = run_cli("run", saved, "--quiet", cwd=tmp_path)
    assert done.returncode == (0 if shown["feasible"] else 3), done.stderr
    from_run = json.loads((tmp_path / "out" / "edited" / "report.json").read_text())
    write_json(tmp_path / "shown.json", shown)  # the same JSON encoding as report.json
    from_gui = json.loads((tmp_path / "shown.json").read_text())
    for report in (from_run, from_gui):
        report.pop("timings_s")  # wall-clock times differ between any two runs
    assert from_gui == from_run


def test_find_placement_shows_the_region_and_a_click_moves_the_part(tmp_path: Path):
    from test_placement import PLACEMENT, cone_job

    server = start(str(cone_job(tmp_path, xyz="xyz: [1.55, 0, 0.005]", extra=PLACEMENT)), port=0)
    try:
        assert server.plan_path().startswith("**Infeasible**")
        message = server.find_placement()
        panel = server._placement
        assert panel.rows and f"{len(panel.rows)} of " in message, message
        assert len(panel._dots) == len(panel.rows) and panel.choice.options[0].startswith("1: ")
        best = panel.rows[0]
        pose = server.move_to_placement(0)
        assert np.allclose(pose, server.session.mesh_pose())
        world = np.asarray(server.session.mesh().vertices) @ pose[:3, :3].T + pose[:3, 3]
        assert np.allclose([(world[:, 0].min() + world[:, 0].max()) / 2, world[:, 2].min()], [best["x"], best["z"]], atol=1e-5)
        assert server.plan_path().startswith("Planned:")
        assert server.last_report()["path"]["exec_time_min"] == pytest.approx(best["exec_time_min"], rel=1e-6)
    finally:
        server.stop()


def test_the_robot_plays_the_trajectory(gui):
    gui.plan_path()
    result = gui._outcome.result
    assert result.feasible, result.reason
    i = len(result.waypoint_time) // 2
    tcp = gui.show_time(float(result.waypoint_time[i]))
    assert np.linalg.norm(tcp[:3, 3] - np.asarray(result.poses)[i][:3, 3]) < 2e-3  # the drawn TCP is on the path
    gui._speedup.value = "100x"  # a minute of motion in well under a second of test
    gui.toggle_play()
    gui.wait_for_playback(timeout_s=30.0)
    assert not gui._player.is_alive(), "the playback did not end"
    assert gui._time.value == pytest.approx(gui._time.max)
    assert gui._play.label == "Play"


# --- the page in a browser ---------------------------------------------------------------------------------


CONTROL_LABELS = ("surface type", "S_f x (m)", "S_f yaw (deg)", "offset d (m)", "alpha (deg)", "du (m)", "dv (m)",
                  "pattern", "spacing (m)", "direction (deg or auto)", "Generate grid", "Check feasibility",
                  "Plan path", "Play", "Save job", "Curve C_0:", "Flattened uv view")


def test_the_page_renders_the_scene_and_the_controls(gui, tmp_path: Path):
    assert shutil.which("chromium"), "chromium is not installed: apt-get install -y --no-install-recommends chromium"
    with browser.HeadlessPage(size=(1280, 800)) as page:
        page.open(gui.url)
        assert page.evaluate("[window.innerWidth, window.innerHeight]") == [1280, 800]  # the viewport, not the window
        page.wait_for_text(CONTROL_LABELS, timeout_s=30)  # fails naming the labels when one never shows
        assert page.evaluate("document.querySelectorAll('canvas').length") >= 1
        shot = page.screenshot(tmp_path / "gui.png")
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[:2] == (800, 1280)
    # The 3D view between the docked uv view (left) and the control panel (right): robot, part,
    # floor grid and shading give many colours; a blank or failed WebGL canvas gives one or two.
    canvas = image[150:650, 480:860].reshape(-1, 3)
    assert len(np.unique(canvas, axis=0)) > 64, "the 3D view looks blank"
    background = np.median(canvas, axis=0)
    assert (np.abs(canvas.astype(int) - background).sum(axis=1) > 30).mean() > 0.01, "the 3D view shows almost nothing"
