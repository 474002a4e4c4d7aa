"""The C++ cell controller (examples/cell_controller), built against the installed package, plans the
same job as the Python driver and writes the same trajectory (to 1e-9)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import freecover_cpp as fc
from freecover_cpp import examples

# Under pytest-xdist (scripts/test.sh) one worker runs this file:
# the controller is built once for all its tests.
pytestmark = pytest.mark.xdist_group("test_cell_controller")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def controller(tmp_path_factory) -> Path:
    prefix = os.environ.get("FREECOVER_INSTALL_PREFIX")
    if not prefix:
        pytest.fail("set FREECOVER_INSTALL_PREFIX to a `cmake --install` prefix of freecover (scripts/test.sh does)")
    build = tmp_path_factory.mktemp("cell_controller_build")
    subprocess.run(["cmake", "-S", str(ROOT / "examples" / "cell_controller"), "-B", str(build),
                    f"-DCMAKE_PREFIX_PATH={prefix}"], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "-j2"], check=True, capture_output=True)
    return build / "cell_controller"


def read_csv(path: Path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_cell_controller_reproduces_the_python_trajectory(controller, tmp_path):
    out = tmp_path / "py"
    subprocess.run([sys.executable, "-m", "freecover_cpp", "run", "--example", "cone", "--out", str(out), "--quiet"],
                   check=True)
    job = fc.load_job(examples.example_job("cone"))
    cpp_csv = tmp_path / "cpp_trajectory.csv"
    done = subprocess.run([str(controller), str(out / "planner_config.txt"), str(job.mesh.file),
                           "--units", job.mesh.units, "--out", str(cpp_csv)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    py_header, py = read_csv(out / "trajectory.csv")
    cpp_header, cpp = read_csv(cpp_csv)
    assert cpp_header == py_header
    assert cpp.shape == py.shape and len(py) > 10
    np.testing.assert_allclose(cpp, py, rtol=0, atol=1e-9)


def test_cell_controller_rejects_a_bad_config_with_its_line(controller, tmp_path):
    bad = tmp_path / "planner_config.txt"
    bad.write_text("# freecover planner config v1\nrobot.builtin panda\ntask.ofset 0.1\n")
    mesh = tmp_path / "m.off"
    mesh.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    done = subprocess.run([str(controller), str(bad), str(mesh)], capture_output=True, text=True)
    assert done.returncode == 2
    assert f"{bad}:3: task.ofset: unknown key" in done.stderr
