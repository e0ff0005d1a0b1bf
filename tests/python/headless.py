"""Debian's Chromium, headless, driven through Debian's ChromeDriver over the W3C WebDriver
protocol (plain HTTP and JSON: the standard library is enough). The driver is started on a free
port in a process group of its own, and the group is stopped by its pid when the `Browser`
closes, also when a test fails.
"""
import base64
import json
import os
import signal
import socket
import subprocess
import time
import urllib.request

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

# Waits for every image to finish loading and for every video's metadata (or its error), then
# reports each: what a reader's browser would have shown.
MEDIA_SCRIPT = """
const done = arguments[arguments.length - 1];
const images = [...document.images], videos = [...document.querySelectorAll('video')];
const settled = (el, events) => new Promise(resolve => {
  if (el instanceof HTMLImageElement ? el.complete : (el.readyState >= 1 || el.error)) return resolve();
  for (const e of events) el.addEventListener(e, resolve, {once: true});
});
Promise.all([...images.map(i => settled(i, ['load', 'error'])), ...videos.map(v => settled(v, ['loadedmetadata', 'error']))])
  .then(() => done({
    images: images.map(i => ({alt: i.alt, width: i.naturalWidth, height: i.naturalHeight})),
    videos: videos.map(v => ({ready: v.readyState, error: v.error ? v.error.code : null, width: v.videoWidth,
                              height: v.videoHeight, duration: v.duration})),
    table_rows: document.querySelectorAll('table tbody tr').length,
    title: document.title,
  }));
"""


def available():
    return os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK)


def skip_unless_available():
    """A pytest mark: skip without the browser, but fail under ARMSIM_REQUIRE_TOOLS=1 (CI), which
    must not pass by skipping."""
    import pytest
    why = "needs Debian's chromium and chromium-driver (scripts/setup installs them)"
    if os.environ.get("ARMSIM_REQUIRE_TOOLS") == "1" and not available():
        raise RuntimeError(why + " (and ARMSIM_REQUIRE_TOOLS=1)")
    return pytest.mark.skipif(not available(), reason=why)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Browser:
    def __init__(self, width=1280, height=1000, workdir=None):
        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        log = open(os.path.join(workdir, "chromedriver.log"), "wb") if workdir else subprocess.DEVNULL
        # Its own process group: the browsers it starts are stopped with it.
        self.driver = subprocess.Popen([CHROMEDRIVER, f"--port={self.port}"], stdout=log, stderr=log,
                                       start_new_session=True)
        self.session = None
        try:
            self._wait_ready()
            caps = {"capabilities": {"alwaysMatch": {
                "browserName": "chrome",
                "goog:chromeOptions": {"binary": CHROMIUM, "args": [
                    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    f"--window-size={width},{height}", "--hide-scrollbars"]},
                "goog:loggingPrefs": {"browser": "ALL"},
                "timeouts": {"script": 60000, "pageLoad": 60000}}}}
            self.session = self._call("POST", "/session", caps)["sessionId"]
        except BaseException:
            self.close()
            raise

    def _call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.base + path, data=data, method=method,
                                         headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(request, timeout=120) as response:
            return json.loads(response.read())["value"]

    def _wait_ready(self):
        deadline = time.monotonic() + 30
        while True:
            try:
                if self._call("GET", "/status").get("ready"):
                    return
            except OSError:
                pass
            if time.monotonic() > deadline or self.driver.poll() is not None:
                raise RuntimeError(f"chromedriver did not start on port {self.port}")
            time.sleep(0.1)

    def open(self, path):
        self._call("POST", f"/session/{self.session}/url", {"url": "file://" + os.path.abspath(path)})

    def media(self):
        return self._call("POST", f"/session/{self.session}/execute/async", {"script": MEDIA_SCRIPT, "args": []})

    def console(self):
        """The browser's log since the last call: console messages, failed loads, script errors."""
        return self._call("POST", f"/session/{self.session}/se/log", {"type": "browser"})

    def screenshot(self, path):
        png = base64.b64decode(self._call("GET", f"/session/{self.session}/screenshot"))
        with open(path, "wb") as f:
            f.write(png)
        return png

    def close(self):
        try:
            if self.session:
                self._call("DELETE", f"/session/{self.session}")
        except OSError:
            pass
        finally:
            self.session = None
            try:
                os.killpg(self.driver.pid, signal.SIGTERM)
                self.driver.wait(10)
            except ProcessLookupError:
                pass
            except subprocess.TimeoutExpired:
                os.killpg(self.driver.pid, signal.SIGKILL)
                self.driver.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
