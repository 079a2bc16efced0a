"""Rerun's web viewer in headless Chromium: serve a recording, take screenshots.

The recording is served by the documented command, ``rerun --serve-web --bind
127.0.0.1 ...``; Chromium is driven over its DevTools pipe (no network socket),
resolves no host names, and everything listens on the loopback address only.
Every wait is bounded, and both processes are ended on exit.

Used by ``test_web_viewer.py`` and, as a script, to take the README's
screenshots::

    python tests/viz/browser.py run.rrd shot.png [--width 1600 --height 1000 --wait 40]
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import os
import select
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import quote

import numpy as np

CHROMIUM = Path("/usr/bin/chromium")
RERUN_CLI = Path(sys.executable).with_name("rerun")
LOOPBACK = "127.0.0.1"
SERVER_START_S = 30.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def wait_for_port(port: int, process: subprocess.Popen, deadline: float, log: Path) -> None:
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"rerun server exited with status {process.returncode}: {log.read_text()[-2000:]}")
        try:
            with socket.create_connection((LOOPBACK, port), timeout=1):
                return
        except OSError:
            time.sleep(0.2)
    raise TimeoutError(f"nothing listens on {LOOPBACK}:{port} after {SERVER_START_S} s")


def stop(process: subprocess.Popen) -> None:
    """End a process we started, and its children (it leads its own process group)."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


class DevToolsPipe:
    """Chrome DevTools Protocol over ``--remote-debugging-pipe`` (fds 3 and 4, NUL-framed JSON)."""

    def __init__(self, args: list[str], log: Path) -> None:
        cmd_read, self._cmd = os.pipe()
        self._resp, resp_write = os.pipe()

        def child_fds() -> None:  # runs in the child before exec
            os.dup2(cmd_read, 3)
            os.dup2(resp_write, 4)

        with open(log, "wb") as err:
            self.process = subprocess.Popen(
                [*args, "--remote-debugging-pipe"],
                stdin=subprocess.DEVNULL,
                stdout=err,
                stderr=err,
                preexec_fn=child_fds,
                pass_fds=(3, 4),
                start_new_session=True,
            )
        os.close(cmd_read)
        os.close(resp_write)
        self._buffer = b""
        self._id = 0

    def call(self, method: str, params: dict | None = None, session: str | None = None, timeout: float = 30.0):
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._cmd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply["result"]
            ready, _, _ = select.select([self._resp], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                raise TimeoutError(f"no DevTools reply to {method} within {timeout} s")
            chunk = os.read(self._resp, 1 << 20)
            if not chunk:
                raise EOFError("chromium closed its DevTools pipe")
            self._buffer += chunk

    def close(self) -> None:
        try:
            if self.process.poll() is None:
                self.call("Browser.close", timeout=5)
                self.process.wait(timeout=5)
        except (OSError, RuntimeError, TimeoutError, EOFError, subprocess.TimeoutExpired):
            pass
        finally:
            stop(self.process)
            os.close(self._cmd)
            os.close(self._resp)


def rgb_of(png: bytes) -> np.ndarray:
    """The screenshot as an ``(h, w, 3)`` int array."""
    from PIL import Image  # Pillow comes with rerun-sdk

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


class Viewer:
    """A page of the web viewer showing one recording (see :func:`open_viewer`)."""

    def __init__(self, browser: DevToolsPipe, session: str) -> None:
        self.browser, self.session = browser, session

    def screenshot(self) -> bytes:
        return base64.b64decode(self.browser.call("Page.captureScreenshot", {"format": "png"}, self.session)["data"])

    def wait_for(self, done: Callable[[np.ndarray], bool], timeout: float, shot: Path | None = None) -> np.ndarray:
        """Screenshots every second until ``done(rgb)`` holds on two equal ones (the recording has
        finished loading) or ``timeout`` passes; the last one."""
        deadline = time.monotonic() + timeout
        rgb = previous = np.zeros((1, 1, 3), dtype=int)
        while time.monotonic() < deadline:
            time.sleep(1.5)
            png = self.screenshot()
            if shot is not None:
                shot.write_bytes(png)
            previous, rgb = rgb, rgb_of(png)
            if previous.shape == rgb.shape and np.abs(previous - rgb).mean() < 0.2 and done(rgb):
                break
        return rgb


@contextmanager
def open_viewer(rrd: Path, workdir: Path, width: int = 1280, height: int = 800) -> Iterator[Viewer]:
    """Serve ``rrd`` on the loopback address and open it in headless Chromium.

    Logs go to ``workdir`` (``rerun.log``, ``chromium.log``); both processes
    are ended when the block exits.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    grpc_port, web_port = free_port(), free_port()
    server_log = workdir / "rerun.log"
    with open(server_log, "wb") as log:
        server = subprocess.Popen(
            [str(RERUN_CLI), "--serve-web", "--bind", LOOPBACK, "--port", str(grpc_port),
             "--web-viewer-port", str(web_port), str(rrd)],
            stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True,
            env={**os.environ, "RUST_LOG": "warn"},
        )
    browser = None
    try:
        deadline = time.monotonic() + SERVER_START_S
        wait_for_port(web_port, server, deadline, server_log)
        wait_for_port(grpc_port, server, deadline, server_log)
        browser = DevToolsPipe(
            [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--disable-default-apps", "--no-default-browser-check",
             # resolve no host name: only the loopback address is reachable
             f"--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE {LOOPBACK}",
             f"--user-data-dir={workdir / 'chromium-profile'}", f"--window-size={width},{height}"],
            workdir / "chromium.log",
        )
        target = browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = browser.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        browser.call("Emulation.setDeviceMetricsOverride",
                     {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session)
        proxy = f"rerun+http://{LOOPBACK}:{grpc_port}/proxy"
        browser.call("Page.navigate", {"url": f"http://{LOOPBACK}:{web_port}/?url={quote(proxy, safe='')}"}, session)
        yield Viewer(browser, session)
    finally:
        if browser is not None:
            browser.close()
        stop(server)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Screenshot a recording in Rerun's web viewer")
    parser.add_argument("rrd", type=Path)
    parser.add_argument("png", type=Path)
    parser.add_argument("--width", type=int, default=1600)
    parser.add_argument("--height", type=int, default=1000)
    parser.add_argument("--wait", type=float, default=40.0, help="seconds to let the viewer load and render")
    args = parser.parse_args(argv)
    workdir = args.png.with_suffix(".logs")
    with open_viewer(args.rrd.resolve(), workdir, args.width, args.height) as viewer:
        time.sleep(args.wait)
        args.png.write_bytes(viewer.screenshot())
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
