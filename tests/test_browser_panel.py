"""Notebook 00's panel in a real browser: JupyterLab in headless Chromium (outside the default suite).

    apt-get install chromium chromium-driver        # Debian's packages: /usr/bin/chromium, /usr/bin/chromedriver
    python -m pytest -m browser tests/test_browser_panel.py

The test starts a JupyterLab server on this checkout (VGPL_BUDGET=smoke), opens
notebooks/00_world_tour.ipynb in headless Chromium through ChromeDriver, runs the notebook,
waits for the panel's widgets to render, clicks the `rotate_left` button and waits for the
status line to say `t=1  rotate_left`, then saves a screenshot (`VGPL_SCREENSHOT`, default
panel_in_jupyterlab.png in the system's temp folder). It speaks the W3C WebDriver protocol to
ChromeDriver with urllib (plain JSON over HTTP), so it needs no Python package beyond the
suite's own.
"""
from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
NOTEBOOK = "notebooks/00_world_tour.ipynb"
# the flags this machine's closed network needs (no background connections, no sandbox as root)
CHROME_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--disable-dev-shm-usage", "--window-size=1400,1100"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_http(url: str, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            urllib.request.urlopen(url, timeout=2).close()
            return
        except (urllib.error.URLError, OSError):
            time.sleep(0.3)
    raise TimeoutError(f"{what} did not answer at {url} within {timeout:.0f} s")


class WebDriver:
    """The few W3C WebDriver commands the check needs, over HTTP to ChromeDriver."""

    def __init__(self, port: int, user_data_dir: str) -> None:
        self.base = f"http://127.0.0.1:{port}"
        caps = {"capabilities": {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": {
            "binary": CHROMIUM, "args": CHROME_ARGS + [f"--user-data-dir={user_data_dir}"]}}}}
        self.session = self._call("POST", "/session", caps)["sessionId"]

    def _call(self, method: str, path: str, body: dict | None = None):
        data = json.dumps(body if body is not None else {}).encode() if method == "POST" else None
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=60) as resp:
                return json.loads(resp.read())["value"]
        except urllib.error.HTTPError as err:
            raise RuntimeError(f"WebDriver {method} {path}: {err.read().decode()[:500]}") from None

    def get(self, url: str) -> None:
        self._call("POST", f"/session/{self.session}/url", {"url": url})

    def js(self, script: str, *args):
        return self._call("POST", f"/session/{self.session}/execute/sync", {"script": script, "args": list(args)})

    def screenshot(self, path: Path) -> Path:
        png = base64.b64decode(self._call("GET", f"/session/{self.session}/screenshot"))
        path.write_bytes(png)
        return path

    def wait(self, script: str, timeout: float, what: str):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            value = self.js(script)
            if value:
                return value
            time.sleep(0.5)
        raise TimeoutError(f"waited {timeout:.0f} s for {what}")

    def quit(self) -> None:
        try:
            self._call("DELETE", f"/session/{self.session}")
        except (RuntimeError, OSError):
            pass


@pytest.fixture
def lab(tmp_path):
    """A JupyterLab server on this checkout, its notebooks run at the smoke budget: (port, token)."""
    port, token = _free_port(), "vgpl-browser-check"
    env = {**os.environ, "VGPL_BUDGET": "smoke", "MPLBACKEND": "Agg",
           "JUPYTER_CONFIG_DIR": str(tmp_path / "config"), "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
           "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "workspaces")}
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
           f"--IdentityProvider.token={token}", "--LabApp.expose_app_in_browser=True", "--allow-root",
           f"--ServerApp.root_dir={ROOT}"]
    # user settings of this server only: no "get notified about Jupyter news?" prompt over the panel
    news = tmp_path / "settings" / "@jupyterlab" / "apputils-extension" / "notification.jupyterlab-settings"
    news.parent.mkdir(parents=True)
    news.write_text(json.dumps({"fetchNews": "false"}))
    env["JUPYTERLAB_SETTINGS_DIR"] = str(tmp_path / "settings")
    log = open(tmp_path / "jupyterlab.log", "w")
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        _wait_http(f"http://127.0.0.1:{port}/api/status?token={token}", 60, "JupyterLab")
        yield port, token
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture
def browser(tmp_path):
    if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
        pytest.skip(f"needs Debian's chromium and chromium-driver ({CHROMIUM}, {CHROMEDRIVER}): "
                    "apt-get install chromium chromium-driver")
    port = _free_port()
    proc = subprocess.Popen([CHROMEDRIVER, f"--port={port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    driver = None
    try:
        _wait_http(f"http://127.0.0.1:{port}/status", 20, "ChromeDriver")
        driver = WebDriver(port, str(tmp_path / "chromium-profile"))
        yield driver
    finally:
        if driver is not None:
            driver.quit()
        proc.terminate()
        proc.wait(10)


BUTTON = "[...document.querySelectorAll('.jupyter-widgets button')].find(b => b.textContent.trim() === arguments[0])"
# the notebook's panel once its kernel has started (WebDriver awaits a returned promise)
KERNEL_READY = """
for (const w of window.jupyterapp.shell.widgets('main')) {
  if (w.sessionContext && w.content) {
    return w.sessionContext.ready.then(() => !!(w.sessionContext.session && w.sessionContext.session.kernel));
  }
}
return false;
"""
STATUS = ("[...document.querySelectorAll('.widget-html-content')].map(e => e.textContent)"
          ".find(t => t.includes('target:')) || ''")


def test_panel_moves_the_robot_in_jupyterlab(lab, browser):
    port, token = lab
    browser.get(f"http://127.0.0.1:{port}/lab/tree/{NOTEBOOK}?token={token}")
    browser.wait("return !!(window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell'))", 90,
                 "JupyterLab to open the notebook")
    browser.wait(KERNEL_READY, 120, "the notebook's kernel")
    browser.js("return window.jupyterapp.commands.execute('notebook:run-all-cells').then(() => true);")
    browser.wait(f"return !!{BUTTON.replace('arguments[0]', repr('rotate_left (q)'))}", 180,
                 "the panel's buttons to render (is jupyterlab_widgets installed?)")
    before = browser.wait(f"return {STATUS}", 30, "the panel's status line")
    assert "t=0" in before and "target: tv" in before, before
    browser.js(f"{BUTTON.replace('arguments[0]', repr('rotate_left (q)'))}.click(); return true;")
    after = browser.wait(f"const s = {STATUS}; return s.includes('t=1') ? s : ''", 30,
                         "the status line to show step 1 after the click")
    assert "rotate_left" in after, after
    shot = Path(os.environ.get("VGPL_SCREENSHOT", Path(tempfile.gettempdir()) / "panel_in_jupyterlab.png"))
    browser.js("[...document.querySelectorAll('.jupyter-widgets button')].find("
               "b => b.textContent.includes('rotate_left')).scrollIntoView({block: 'start'}); return true;")
    time.sleep(0.5)
    browser.screenshot(shot)
    assert shot.stat().st_size > 10_000
    print(f"screenshot: {shot}")
