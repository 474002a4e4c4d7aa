"""Headless Chromium views of the interface, for the browser test in CI and the README screenshot.

Debian's `chromium` is driven over the DevTools protocol (a websocket; the `websockets` package
comes with viser), so a check can wait until the page shows what it should, instead of guessing
a delay: the page is filled over its own websocket after it loads.
"""

from __future__ import annotations

import base64
import itertools
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

# TOOLCHAIN.md's flags for a headless Chromium without a GPU, sandbox or network chatter.
HEADLESS_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars")


class BrowserMissingError(RuntimeError):
    """Chromium is not installed."""


def chromium() -> str:
    """The chromium executable; BrowserMissingError with the install command when there is none."""
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        raise BrowserMissingError("chromium is not installed: apt-get install -y --no-install-recommends chromium")
    return path


class HeadlessPage:
    """One page of a headless Chromium of its own (fresh profile), at `size` pixels. Use as a context manager."""

    def __init__(self, size: tuple[int, int] = (1280, 800), timeout_s: float = 30.0):
        self._timeout_s = timeout_s
        self.size = size
        self._profile = tempfile.TemporaryDirectory(prefix="freecover-chromium-")
        self._process = subprocess.Popen(
            [chromium(), *HEADLESS_FLAGS, f"--user-data-dir={self._profile.name}", f"--window-size={size[0]},{size[1]}",
             "--remote-debugging-port=0", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)  # its own process group: close() ends the renderers and helpers too
        self._ids = itertools.count(1)
        try:
            self._socket = connect(self._page_socket_url(), max_size=None, open_timeout=timeout_s)
        except BaseException:
            self.close()
            raise

    def _page_socket_url(self) -> str:
        # With port 0 Chromium picks a free port and writes it to DevToolsActivePort in the profile.
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        deadline = time.monotonic() + self._timeout_s
        while not (port_file.is_file() and port_file.read_text().strip()):
            if self._process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"chromium did not start its DevTools endpoint (exit status {self._process.poll()})")
            time.sleep(0.05)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=self._timeout_s) as response:
            targets = json.load(response)
        return next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")

    def call(self, method: str, **params: Any) -> dict:
        """Sends one DevTools command and returns its result (events in between are dropped)."""
        request_id = next(self._ids)
        self._socket.send(json.dumps({"id": request_id, "method": method, "params": params}))
        while True:
            message = json.loads(self._socket.recv(timeout=self._timeout_s))
            if message.get("id") == request_id:
                if "error" in message:
                    raise RuntimeError(f"chromium {method}: {message['error']}")
                return message.get("result", {})

    def open(self, url: str) -> None:
        # A page that is not enabled and in front gets no frames drawn, and captureScreenshot waits forever.
        self.call("Page.enable")
        self.call("Page.bringToFront")
        # --window-size is the window's outer size: the new headless mode keeps room for browser chrome
        # in it (a 1280x800 window has a 1280x657 viewport). The page's own viewport is set exactly here.
        width, height = self.size
        self.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
        self.call("Page.navigate", url=url)

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"JavaScript error in {expression!r}: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float = 30.0) -> None:
        """Waits until the JavaScript expression is true in the page; TimeoutError otherwise."""
        deadline = time.monotonic() + timeout_s
        while not self.evaluate(expression):
            if time.monotonic() > deadline:
                raise TimeoutError(f"the page did not get to {expression!r} within {timeout_s} s")
            time.sleep(0.1)

    def wait_for_text(self, texts: tuple[str, ...], timeout_s: float = 30.0) -> None:
        """Waits until every one of `texts` is in the visible text of the page."""
        checks = " && ".join(f"document.body.innerText.includes({json.dumps(t)})" for t in texts)
        self.wait_for(f"document.body !== null && {checks}", timeout_s)

    def dismiss_notifications(self) -> int:
        """Closes the page's notifications (e.g. viser's note that WebGL runs in software, which it
        always does in a headless Chromium without a GPU); returns how many were closed."""
        return self.evaluate(
            "(() => { const b = [...document.querySelectorAll('.mantine-Notification-root button')];"
            " b.forEach(x => x.click()); return b.length; })()")

    def html(self) -> str:
        return self.evaluate("document.documentElement.outerHTML")

    def text(self) -> str:
        """The page's visible text."""
        return self.evaluate("document.body.innerText")

    def screenshot(self, path: str | Path) -> Path:
        """Writes a PNG of the viewport to `path`."""
        path = Path(path)
        # The 3D view draws on demand and a capture waits for the next frame: a style change that
        # looks like nothing makes the compositor draw one.
        self.evaluate("document.body.style.opacity = document.body.style.opacity === '0.999' ? '1' : '0.999'")
        path.write_bytes(base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"]))
        return path

    def close(self) -> None:
        if hasattr(self, "_socket"):
            self._socket.close()
        self._signal_group(signal.SIGTERM)
        try:
            self._process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._signal_group(signal.SIGKILL)
            self._process.wait()
        # Helper processes can still be writing the profile for a moment after the main one exits.
        for _ in range(50):
            try:
                self._profile.cleanup()
                return
            except OSError:
                time.sleep(0.1)
        self._profile.cleanup()

    def _signal_group(self, sig: int) -> None:
        try:
            os.killpg(self._process.pid, sig)
        except ProcessLookupError:
            pass

    def __enter__(self) -> "HeadlessPage":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
