"""freecover: constrained robotic coverage path planning on 3D freeform surfaces.

The C++ core lives in ``freecover_cpp._core``; this package re-exports it and adds the
Python driver (mesh loading, job files, the command line, reports and the browser view).
"""

import os as _os

# Development only: FREECOVER_CORE_DIR names a CMake build's cpp/bindings folder holding _core.
if _os.environ.get("FREECOVER_CORE_DIR"):
    __path__.insert(0, _os.environ["FREECOVER_CORE_DIR"])  # noqa: F821 (package __path__)

from ._core import *  # noqa: E402,F401,F403  (the C++ API: RobotModel, Planner, build_uv_grid, errors, ...)
from ._core import __version__  # noqa: E402,F401
from .mesh_io import Mesh, MeshWarning, load_mesh  # noqa: E402
from .job import Job, JobError, dump_job, load_job  # noqa: E402
