"""freecover: constrained robotic coverage path planning on 3D freeform surfaces.

The C++ core lives in ``freecover_cpp._core``; this package re-exports it and adds the
Python driver (mesh loading, job files, the command line, reports and the browser view).
"""

from ._core import *  # noqa: F401,F403  (the C++ API: RobotModel, Planner, build_uv_grid, errors, ...)
from ._core import __version__  # noqa: F401
