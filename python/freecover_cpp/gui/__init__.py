"""The operator interface (paper Section III-B, Fig. 4) in the browser, on viser.

``python -m freecover_cpp gui [JOB.yaml | --example NAME] [--port N]`` calls serve(); tests and
scripts use start(), which returns a running GuiServer they can drive without a browser.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Optional

from .. import _core
from ..examples import example_job
from .app import GuiServer
from .session import Session

__all__ = ["GuiServer", "Session", "serve", "start"]

DEFAULT_EXAMPLE = "curvy"


def _job_file(job_path: Optional[str], example: Optional[str]) -> Path:
    if job_path is not None and example is not None:
        raise _core.InvalidInputError("give either a job file or --example, not both")
    if job_path is not None:
        return Path(job_path)
    return example_job(example or DEFAULT_EXAMPLE)


def start(job_path: Optional[str], port: int = 8080, example: Optional[str] = None,
          host: str = "127.0.0.1") -> GuiServer:
    """Opens the job (a job.yaml, a bundled example by name, or the curvy example when neither is
    given) and serves its interface on host:port (port 0 picks a free one). Returns at once."""
    return GuiServer(Session(_job_file(job_path, example)), port=port, host=host)


def serve(job_path: Optional[str], port: int = 8080, example: Optional[str] = None) -> None:
    """start(), print the address, and serve until Ctrl-C."""
    server = start(job_path, port=port, example=example)
    print(f"freecover interface: {server.url}  (Ctrl-C stops)", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
