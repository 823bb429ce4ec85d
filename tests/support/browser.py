"""A real headless browser for the tests of HTML pages: Debian's ``chromium-headless-shell``
(installed by ``.ci/run``), driven directly through the Chrome DevTools Protocol over
``--remote-debugging-pipe`` (file descriptors 3 and 4, NUL-separated JSON), so no client library
is needed.

`inspect_page(path)` loads a page and returns what the page tests assert on: every image with its
``naturalWidth``, every link's target, every console error, failed load or uncaught exception,
and a screenshot.
"""

from __future__ import annotations

import base64
import json
import os
import pathlib
import select
import shutil
import subprocess
import tempfile
import time

import pytest

FLAGS = (
    "--headless",
    "--no-sandbox",  # CI runs as root
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-pipe",
)
CANDIDATES = ("chromium-headless-shell", "/usr/lib/chromium/chromium-headless-shell")
REASON = (
    "chromium-headless-shell is not installed (.ci/run installs it: apt-get install chromium-headless-shell)"
)

#: What the page shows: its images (as loaded) and its links (as the browser resolved them).
PROBE = """JSON.stringify({
  images: [...document.images].map(i => ({src: i.currentSrc || i.src, width: i.naturalWidth,
                                           complete: i.complete})),
  links: [...document.links].map(a => a.href),
  title: document.title, text: document.body.innerText})"""


def browser_binary() -> str:
    """The headless shell's path; skips the test with a visible reason when it is absent."""
    for name in CANDIDATES:
        found = shutil.which(name) or (name if os.path.isfile(name) and os.access(name, os.X_OK) else None)
        if found:
            return found
    pytest.skip(REASON)


class _Pipe:
    """One CDP connection: commands out on the child's fd 3, replies and events in from its fd 4."""

    def __init__(self, exe: str, profile: str):
        to_child, self._w = os.pipe()
        self._r, from_child = os.pipe()

        def wire():  # runs in the child before exec, before close_fds keeps only 3 and 4
            os.dup2(to_child, 3)
            os.dup2(from_child, 4)

        self.proc = subprocess.Popen(
            [exe, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            pass_fds=(3, 4),
            preexec_fn=wire,
        )
        os.close(to_child)
        os.close(from_child)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []

    def send(self, method: str, params: dict | None = None, session: str | None = None, timeout=30.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        reply = self._wait(lambda m: m.get("id") == self._id, timeout)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error']}")
        return reply.get("result", {})

    def wait_event(self, method: str, timeout=30.0) -> dict:
        for i, e in enumerate(self.events):
            if e.get("method") == method:
                return self.events.pop(i)
        return self._wait(lambda m: m.get("method") == method, timeout, keep=False)

    def _wait(self, done, timeout, keep=True):
        end = time.monotonic() + timeout
        while True:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                msg = json.loads(raw)
                if done(msg):
                    if keep and "method" in msg:
                        self.events.append(msg)
                    return msg
                if "method" in msg:
                    self.events.append(msg)
            left = end - time.monotonic()
            if left <= 0 or self.proc.poll() is not None:
                raise TimeoutError("the browser did not answer")
            ready, _, _ = select.select([self._r], [], [], left)
            if ready:
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise RuntimeError("the browser closed its pipe")
                self._buf += chunk

    def close(self):
        try:
            self.send("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._w)
        os.close(self._r)


def errors_of(events: list[dict]) -> list[str]:
    """Console errors, failed loads (the browser's own log) and uncaught exceptions."""
    out = []
    for e in events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console: " + " ".join(str(a.get("value", a.get("description"))) for a in p["args"]))
        elif m == "Runtime.exceptionThrown":
            out.append("exception: " + p["exceptionDetails"].get("text", ""))
        elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
            out.append(f"log: {p['entry'].get('text')} {p['entry'].get('url', '')}".strip())
    return out


def inspect_page(path, width: int = 1280, height: int = 900) -> dict:
    """Load the HTML file `path` in the headless browser (a fresh profile) and return
    ``{"images": [{src, width, complete}], "links": [url], "errors": [str], "title": str,
    "text": the page's visible text, "screenshot": PNG bytes}``."""
    exe = browser_binary()
    url = pathlib.Path(path).resolve().as_uri()
    with tempfile.TemporaryDirectory(prefix="gi-browser-") as profile:
        cdp = _Pipe(exe, profile)
        try:
            target = cdp.send("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = cdp.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            for domain in ("Runtime", "Log", "Page"):
                cdp.send(f"{domain}.enable", session=session)
            cdp.send(
                "Emulation.setDeviceMetricsOverride",
                {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                session=session,
            )
            cdp.events.clear()
            cdp.send("Page.navigate", {"url": url}, session=session)
            cdp.wait_event("Page.loadEventFired")
            value = cdp.send(
                "Runtime.evaluate", {"expression": PROBE, "returnByValue": True}, session=session
            )
            page = json.loads(value["result"]["value"])
            shot = cdp.send("Page.captureScreenshot", {"format": "png"}, session=session)
            page["screenshot"] = base64.b64decode(shot["data"])
            page["errors"] = errors_of(cdp.events)
        finally:
            cdp.close()
    return page
