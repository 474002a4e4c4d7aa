"""docs/gui.png: the interface after Plan path on a bundled example, in headless Chromium.

    python -m freecover_cpp.gui.screenshot [OUT.png] [--example NAME] [--size 1280x800]

Starts the interface on a free port, plans the example (arrangement 1) as the Plan path button
does, opens the page at `size` (the viewport, exactly) and captures it once the controls and the
results are on it.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from . import browser, start

LABELS = ("Plan path", "Curve C_0:", "Flattened uv view", "feasible")


def capture(out: str | Path, example: str = "curvy", size: tuple[int, int] = (1280, 800), settle_s: float = 3.0) -> Path:
    """Plans `example` in a new interface and writes a screenshot of its page to `out`; returns out."""
    server = start(None, port=0, example=example)
    try:
        message = server.plan_path()
        report = server.last_report()
        if report is None or not report["feasible"]:
            raise RuntimeError(f"{example} did not plan: {message}")
        with browser.HeadlessPage(size=size) as page:
            page.open(server.url)
            page.wait_for_text(LABELS, timeout_s=60)
            page.wait_for("document.querySelectorAll('canvas').length >= 1", timeout_s=30)
            time.sleep(settle_s)  # the scene's meshes and lines arrive over the websocket after the text
            page.dismiss_notifications()
            time.sleep(1.0)  # the notification's closing animation
            out = Path(out)
            out.parent.mkdir(parents=True, exist_ok=True)
            return page.screenshot(out)
    finally:
        server.stop()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m freecover_cpp.gui.screenshot", description=__doc__.split("\n")[0])
    parser.add_argument("out", nargs="?", default="docs/gui.png")
    parser.add_argument("--example", default="curvy")
    parser.add_argument("--size", default="1280x800", help="viewport WIDTHxHEIGHT in pixels")
    args = parser.parse_args(argv)
    width, height = (int(n) for n in args.size.lower().split("x"))
    print(capture(args.out, args.example, (width, height)))


if __name__ == "__main__":
    main()
