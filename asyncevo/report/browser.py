"""Drive a headless chromium over the DevTools protocol on a pipe (``--remote-debugging-pipe``).

No dependency beyond the standard library: chromium reads JSON messages (NUL-terminated) on file
descriptor 3 and writes on 4. Used by the report's browser tests and to take screenshots of reports::

    with Browser() as browser:
        page = browser.open(Path("report.html").resolve().as_uri(), width=1280, height=900)
        page.wait_for("window.asyncevoReport && window.asyncevoReport.ready")
        page.screenshot(Path("report.png"))

Every page records console messages, uncaught exceptions, log entries and every network request it
makes (:attr:`Page.requests`), so a test can check that a report fetches nothing.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--disable-extensions", "--mute-audio", "--hide-scrollbars",
    "--host-resolver-rules=MAP * ~NOTFOUND",  # belt and braces: nothing can resolve a host name
)


class BrowserError(RuntimeError):
    """The browser could not be started, or a DevTools call failed or timed out."""


def find_chromium() -> str | None:
    """The chromium executable: ``$ASYNCEVO_CHROMIUM`` or the first of the usual names on PATH."""
    env = os.environ.get("ASYNCEVO_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


@dataclass
class Page:
    """One browser tab (a flattened DevTools session) and what it logged."""

    browser: "Browser"
    session: str
    target: str
    console: list[dict[str, Any]] = field(default_factory=list)
    exceptions: list[dict[str, Any]] = field(default_factory=list)
    log: list[dict[str, Any]] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)

    def send(self, method: str, params: dict[str, Any] | None = None, timeout: float = 60.0) -> dict[str, Any]:
        return self.browser.send(method, params, session=self.session, timeout=timeout)

    def evaluate(self, expression: str, await_promise: bool = False, timeout: float = 60.0) -> Any:
        """The value of a JavaScript expression (by value); a thrown exception is a BrowserError."""
        res = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": await_promise}, timeout=timeout)
        if "exceptionDetails" in res:
            details = res["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text", "")
            raise BrowserError(f"JavaScript error: {text}")
        return res.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float = 60.0, interval: float = 0.1) -> Any:
        """Poll until ``expression`` is truthy; returns its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"timed out after {timeout:.0f} s waiting for {expression}")
            self.browser.pump(interval)

    def console_errors(self) -> list[str]:
        """Console errors and warnings, uncaught exceptions and error log entries, as text."""
        out = []
        for c in self.console:
            if c.get("type") in ("error", "warning", "assert"):
                out.append(f"console.{c.get('type')}: " + " ".join(str(a.get("value", a.get("description", ""))) for a in c.get("args", [])))
        for e in self.exceptions:
            d = e.get("exceptionDetails", {})
            out.append("exception: " + (d.get("exception", {}).get("description") or d.get("text", "")))
        for entry in self.log:
            if entry.get("level") in ("error", "warning"):
                out.append(f"log.{entry.get('level')}: {entry.get('text', '')} {entry.get('url', '')}".strip())
        return out

    def mouse(self, kind: str, x: float, y: float, buttons: int = 0, button: str = "none", click_count: int = 0) -> None:
        self.send("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": button, "buttons": buttons, "clickCount": click_count})

    def drag(self, x0: float, y0: float, x1: float, y1: float, steps: int = 8) -> None:
        """Press the left button at (x0, y0), move in ``steps`` to (x1, y1), release (CSS pixels)."""
        self.mouse("mouseMoved", x0, y0)
        self.mouse("mousePressed", x0, y0, buttons=1, button="left", click_count=1)
        for k in range(1, steps + 1):
            self.mouse("mouseMoved", x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps, buttons=1, button="left")
        self.mouse("mouseReleased", x1, y1, button="left", click_count=1)

    def screenshot(self, path: Path | None = None, clip: dict[str, float] | None = None, full_page: bool = True) -> bytes:
        """A PNG of the page (``clip``: x, y, width, height in CSS pixels of the document)."""
        params: dict[str, Any] = {"format": "png", "captureBeyondViewport": full_page or clip is not None}
        if clip is not None:
            params["clip"] = {**clip, "scale": 1}
        elif full_page:
            size = self.evaluate("[document.documentElement.scrollWidth, document.documentElement.scrollHeight]")
            params["clip"] = {"x": 0, "y": 0, "width": size[0], "height": size[1], "scale": 1}
        data = base64.b64decode(self.send("Page.captureScreenshot", params, timeout=120)["data"])
        if path is not None:
            Path(path).write_bytes(data)
        return data

    def close(self) -> None:
        self.browser.send("Target.closeTarget", {"targetId": self.target})


class Browser:
    """A headless chromium on a DevTools pipe; a context manager that always ends the process."""

    def __init__(self, executable: str | None = None, extra_flags: tuple[str, ...] = ()) -> None:
        exe = executable or find_chromium()
        if exe is None:
            raise BrowserError("no chromium found (install Debian's chromium or set ASYNCEVO_CHROMIUM)")
        self._profile = tempfile.mkdtemp(prefix="asyncevo-chromium-")
        to_chrome_r, to_chrome_w = os.pipe()
        from_chrome_r, from_chrome_w = os.pipe()

        def child_fds() -> None:  # runs in the child between fork and exec
            a, b = os.dup(to_chrome_r), os.dup(from_chrome_w)  # never 3 or 4 clobbered before it is moved
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [exe, *FLAGS, *extra_flags, f"--user-data-dir={self._profile}", "--remote-debugging-pipe", "about:blank"]
        self.process = subprocess.Popen(args, pass_fds=(3, 4), preexec_fn=child_fds, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._write, self._read = to_chrome_w, from_chrome_r
        self._buffer = b""
        self._next_id = 0
        self._pages: dict[str, Page] = {}
        try:
            self.version = self.send("Browser.getVersion", timeout=30)
        except BrowserError:
            self.close()
            raise

    # -- protocol ----------------------------------------------------------------------------------
    def send(self, method: str, params: dict[str, Any] | None = None, session: str | None = None, timeout: float = 60.0) -> dict[str, Any]:
        self._next_id += 1
        mid = self._next_id
        msg: dict[str, Any] = {"id": mid, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        data = json.dumps(msg).encode() + b"\0"
        try:
            while data:
                data = data[os.write(self._write, data):]
        except OSError as exc:
            raise BrowserError(f"chromium is gone ({exc})") from None
        deadline = time.monotonic() + timeout
        while True:
            reply = self._receive(deadline - time.monotonic(), method)
            if reply.get("id") == mid:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self._dispatch(reply)

    def pump(self, seconds: float) -> None:
        """Handle events for ``seconds``."""
        deadline = time.monotonic() + seconds
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            ready, _, _ = select.select([self._read], [], [], left)
            if not ready:
                return
            self._fill()
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                self._dispatch(json.loads(raw))

    def _fill(self) -> None:
        chunk = os.read(self._read, 1 << 20)
        if not chunk:
            raise BrowserError("chromium closed the DevTools pipe")
        self._buffer += chunk

    def _receive(self, timeout: float, method: str) -> dict[str, Any]:
        deadline = time.monotonic() + max(timeout, 0.0)
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([self._read], [], [], max(left, 0.0))
            if not ready:
                raise BrowserError(f"{method}: no answer from chromium in time")
            self._fill()
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def _dispatch(self, event: dict[str, Any]) -> None:
        page = self._pages.get(event.get("sessionId", ""))
        if page is None:
            return
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.consoleAPICalled":
            page.console.append(params)
        elif method == "Runtime.exceptionThrown":
            page.exceptions.append(params)
        elif method == "Log.entryAdded":
            page.log.append(params.get("entry", {}))
        elif method == "Network.requestWillBeSent":
            page.requests.append(params.get("request", {}).get("url", ""))

    # -- pages -------------------------------------------------------------------------------------
    def open(self, url: str, width: int = 1280, height: int = 900, timeout: float = 60.0) -> Page:
        """A new tab of ``width`` x ``height`` CSS pixels, recording events, navigated to ``url``
        (returns once the load event fired)."""
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session, target)
        self._pages[session] = page
        for domain in ("Runtime", "Log", "Network", "Page"):
            page.send(f"{domain}.enable")
        page.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        page.send("Page.navigate", {"url": url})
        page.wait_for("document.readyState === 'complete'", timeout=timeout)
        return page

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self.send("Browser.close", timeout=5)
            except BrowserError:
                pass
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        for fd in (self._write, self._read):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def screenshot_report(html: Path, png: Path, width: int = 1280, height: int = 900) -> Path:
    """Open a report in headless chromium, wait until its figures are drawn, save a full-page PNG."""
    with Browser() as browser:
        page = browser.open(Path(html).resolve().as_uri(), width=width, height=height)
        page.wait_for("window.asyncevoReport && window.asyncevoReport.ready", timeout=120)
        browser.pump(0.5)
        page.screenshot(Path(png))
    return Path(png)
