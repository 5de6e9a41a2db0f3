"""The HTML reports in a real browser: every image loads, nothing errs in the console.

Headless Chromium (Debian's ``chromium`` package, ``/usr/bin/chromium``; ``make browser``
installs it) is driven through the DevTools protocol over a pipe (``--remote-debugging-pipe``:
JSON messages separated by NUL on file descriptors 3 and 4), with no dependency beyond the
standard library.  The page is loaded from ``file://``; the test collects console errors,
uncaught exceptions, log entries of level error (a missing image is "Failed to load resource:
net::ERR_FILE_NOT_FOUND") and failed network loads, then asks the page for every ``<img>``'s
``naturalWidth``.  A control page with a broken image and a console.error must be caught.
Skipped, saying why, when ``/usr/bin/chromium`` is absent.
"""

from __future__ import annotations

import json
import os
import select
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

import lammpsgran

CHROMIUM = Path("/usr/bin/chromium")
pytestmark = [pytest.mark.lammps, pytest.mark.skipif(not CHROMIUM.exists(), reason=(
    "/usr/bin/chromium is absent: `make browser` (or `apt-get install -y chromium`) installs "
    "Debian's chromium package, which this test drives headless"))]

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--remote-debugging-pipe"]

IMAGES_JS = """
new Promise(done => {
  const imgs = [...document.images];
  const settle = img => img.complete ? Promise.resolve() :
      new Promise(r => { img.onload = r; img.onerror = r; });
  Promise.all(imgs.map(settle)).then(() => done(JSON.stringify(
      imgs.map(i => ({src: i.getAttribute("src"), width: i.naturalWidth})))));
})
"""


class Browser:
    """Headless Chromium with the DevTools protocol on a pipe (fd 3 in, fd 4 out)."""

    def __init__(self):
        self.profile = tempfile.TemporaryDirectory(prefix="lammpsgran-chromium-")
        cmd_r, self._cmd_w = os.pipe()
        self._out_r, out_w = os.pipe()

        def child():
            # chromium wants the pipe on fds 3 (commands) and 4 (replies).  Copies first, so
            # that neither end is overwritten if it already sits on 3 or 4; dup2 makes them
            # inheritable, and every other descriptor of this process is non-inheritable
            # (PEP 446), hence close_fds=False, which would otherwise close 3 and 4 again.
            a, b = os.dup(cmd_r), os.dup(out_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [str(CHROMIUM), *FLAGS, f"--user-data-dir={self.profile.name}", "about:blank"],
            close_fds=False, preexec_fn=child, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        os.close(cmd_r)
        os.close(out_w)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []

    def _read(self, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._out_r], [], [], left)[0]:
                raise TimeoutError("chromium did not answer")
            chunk = os.read(self._out_r, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read(timeout)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float = 60.0) -> dict:
        for i, e in enumerate(self.events):
            if e.get("method") == method:
                return self.events.pop(i)
        while True:
            e = self._read(timeout)
            if e.get("method") == method:
                return e
            self.events.append(e)

    def drain(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                self.events.append(self._read(left))
            except TimeoutError:
                return

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
        except Exception:   # noqa: BLE001 - it may close the pipe before answering
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._cmd_w)
        os.close(self._out_r)
        self.profile.cleanup()


def load(page: Path) -> tuple[list[dict], list[str]]:
    """Open ``page`` headless; returns (images with their naturalWidth, error messages)."""
    b = Browser()
    try:
        target = b.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = b.send("Target.attachToTarget", {"targetId": target,
                                                   "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            b.send(f"{domain}.enable", session=session)
        b.send("Page.navigate", {"url": page.resolve().as_uri()}, session=session)
        b.wait_for("Page.loadEventFired")
        result = b.send("Runtime.evaluate", {"expression": IMAGES_JS, "awaitPromise": True,
                                             "returnByValue": True}, session=session)
        b.drain(0.5)
        images = json.loads(result["result"]["value"])
        errors = []
        for e in b.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                errors.append("console: " + " ".join(str(a.get("value", a.get("description")))
                                                     for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                errors.append("exception: " + p["exceptionDetails"].get("text", ""))
            elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
                errors.append(f"log: {p['entry'].get('text')} {p['entry'].get('url', '')}")
            elif m == "Network.loadingFailed":
                errors.append(f"network: {p.get('errorText')}")
        return images, errors
    finally:
        b.close()


def _assert_clean(page: Path):
    images, errors = load(page)
    assert images, f"{page} has no image"
    broken = [i["src"] for i in images if not i["width"] > 0]
    assert not broken, f"images that did not load: {broken}"
    assert not errors, errors
    return images


def test_the_checker_catches_a_broken_image_and_a_console_error(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text('<!doctype html><html><head><meta charset="utf-8"><title>t</title></head>'
                    '<body><img src="missing.png" alt="x"><script>console.error("boom")</script>'
                    "</body></html>")
    images, errors = load(page)
    assert images == [{"src": "missing.png", "width": 0}]
    assert any("boom" in e for e in errors) and any("ERR_FILE_NOT_FOUND" in e for e in errors)


def test_run_report_loads_cleanly(tmp_path, cli):
    run = tmp_path / "box"
    lammpsgran.run("box", run, progress=False)
    assert cli("report", run)[0] == 0
    images = _assert_clean(run / "report.html")
    names = " ".join(i["src"] for i in images)
    assert "photoelastic" in names and "snapshots" in names and "energy" in names
    # a flow (380 free disks) gets its steady-state verdict; a collision scene does not
    # (test_comparison's two-disk page)
    assert "<th>steady state</th>" in (run / "report.html").read_text()


@pytest.mark.slow
def test_comparison_page_loads_cleanly(tmp_path, cli):
    """`lammpsgran report --compare two-disk` (~30 s: both engines, stability, trade-off)."""
    out = tmp_path / "cmp" / "report.html"
    # the window the scene calls for (its collision): --steps 500 would be free flight
    code, _, err = cli("report", "--compare", "two-disk", "--out", out, "--cases", "2",
                       "--points", "2", "--set", "run.duration=0.07")
    assert code == 0, err
    images = _assert_clean(out)
    assert len(images) >= 5


def test_sweep_page_loads_cleanly(tmp_path):
    """`lammpsgran report SWEEPDIR` of a real 2 x 2 sweep (two mu, two seeds as replicas): every
    figure loads, the replica figures behind the toggle too, and nothing errs."""
    from lammpsgran.analysis.summary import OBSERVABLES
    out = tmp_path / "sw"
    from lammpsgran.sweep import sweep
    sweep("box", {"contact.mu": [0.1, 0.5]}, out, seeds=2, workers=2,
          set=["particles.count=30", "run.steps=300"])
    from lammpsgran.report.sweep_report import sweep_report
    # the page alone (the runs' own pages are test_run_report_loads_cleanly's)
    images = _assert_clean(sweep_report(out, run_reports=False))
    names = [Path(i["src"]).name for i in images if i["src"].startswith("figures/")]
    means = [n for n in names if not n.endswith("-replicas.png")]
    assert "sweep-wall_per_sim_s.png" in means                       # the cost figure
    assert {n[6:-4] for n in means} - {"wall_per_sim_s"} <= set(OBSERVABLES)
    assert sorted(n.replace("-replicas", "") for n in names if n.endswith("-replicas.png")) \
        == sorted(means)                                             # the toggle's twins
