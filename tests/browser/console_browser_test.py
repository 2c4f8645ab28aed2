#!/usr/bin/python3
"""The live console in a real browser (CTest `browser_console`, label browser).

Starts `rigmpc run --console` on the emulator (realtime clock), opens the page in Debian's chromium,
headless, and drives it over the DevTools protocol (python3-websocket): the scopes receive ticks,
the setpoint field and its button set 3 V, the brake field applies 0.5 V, the stop button stops the
run; then the run log must show all three. A screenshot goes to OUT_DIR/console.png.

    console_browser_test.py RIGMPC OUT_DIR
Exit 0 pass, 1 fail, 77 skipped (no chromium or no python3-websocket).
"""
import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

try:
    import websocket  # Debian: python3-websocket
except ImportError:
    print("SKIPPED: browser test: python3-websocket is not installed")
    sys.exit(77)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get_json(url, timeout=2.0):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return json.loads(r.read())


def wait_for(what, predicate, timeout=15.0, period=0.1):
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            value = predicate()
            if value:
                return value
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(period)
    raise AssertionError("timed out waiting for " + what)


class DevTools:
    """The few DevTools protocol calls the test needs, over one page's websocket."""

    def __init__(self, port):
        pages = wait_for("a chromium page", lambda: [t for t in get_json(f"http://127.0.0.1:{port}/json/list")
                                                     if t.get("type") == "page"])
        self.ws = websocket.create_connection(pages[0]["webSocketDebuggerUrl"], timeout=10)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise AssertionError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def eval(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise AssertionError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")


def check_log(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows, "the run log is empty"
    assert any(float(r["r"]) == 3.0 for r in rows), "the log never has r = 3 V"
    assert any(float(r["brake"]) == 0.5 for r in rows), "the log never has the 0.5 V brake"
    last = rows[-1]
    assert int(last["supervisor_state"]) == 3, f"the run did not end stopped: {last}"
    assert float(last["u1"]) == 0.0 and float(last["u2"]) == 0.0, f"the drives are not at zero: {last}"
    print(f"browser test: log {path}: {len(rows)} rows, r = 3 V and brake 0.5 V seen, ends stopped at u = 0")


def run(rigmpc, out):
    os.makedirs(out, exist_ok=True)
    port, devtools_port = free_port(), free_port()
    log = os.path.join(out, "console_run.csv")
    run = subprocess.Popen([rigmpc, "run", "--scenario", "long/operator", "--console", f"127.0.0.1:{port}",
                            "--log", log, "--quiet", "--console-linger", "2"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    profile = tempfile.mkdtemp(prefix="rigmpc-chromium-")
    browser = None
    try:
        base = f"http://127.0.0.1:{port}"
        wait_for("the console", lambda: get_json(base + "/api/state")["running"])
        browser = subprocess.Popen([CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
                                    "--no-first-run", f"--remote-debugging-port={devtools_port}",
                                    f"--user-data-dir={profile}", "--window-size=1280,900", "about:blank"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        page = DevTools(devtools_port)
        page.call("Page.enable")
        page.call("Page.navigate", url=base + "/")
        samples = wait_for("ticks in the scopes", lambda: (page.eval("window.rigmpcConsole ? window.rigmpcConsole.samples : 0") or 0) > 50
                           and page.eval("window.rigmpcConsole.samples"))
        canvases = page.eval("document.querySelectorAll('#speed canvas, #commands canvas, #timing canvas').length")
        assert page.eval("typeof Dygraph") == "function" and canvases >= 3, f"no scopes drawn ({canvases} canvases)"
        print(f"browser test: the scopes received {samples} samples, {canvases} canvases drawn")
        page.eval("document.getElementById('setpoint').value = '3'; document.getElementById('set').click(); true")
        wait_for("the 3 V setpoint", lambda: (lambda s: s["manual"] and s["setpoint"] == 3.0)(get_json(base + "/api/state")))
        page.eval("document.getElementById('brake').value = '0.5'; document.getElementById('apply-brake').click(); true")
        wait_for("the 0.5 V brake", lambda: get_json(base + "/api/state")["brake"] == 0.5)
        wait_for("the shaft at 3 V on the page", lambda: abs(page.eval("window.rigmpcConsole.last.y") - 3.0) < 0.1, timeout=5)
        time.sleep(1.0)
        shot = page.call("Page.captureScreenshot", format="png")
        import base64
        with open(os.path.join(out, "console.png"), "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        print(f"browser test: screenshot {os.path.join(out, 'console.png')}")
        page.eval("document.getElementById('stop').click(); true")
        wait_for("the end on the page", lambda: page.eval("window.rigmpcConsole.ended"))
        reason = page.eval("document.getElementById('reason').textContent")
        assert "operator stop" in reason, f"the page says {reason!r}"
        print(f"browser test: the page shows {reason!r} and the metrics table")
        output, _ = run.communicate(timeout=20)
        assert run.returncode == 0, f"rigmpc run exited {run.returncode}:\n{output}"
        assert "stopped: operator stop" in output, output
        check_log(log)
    finally:
        if browser:
            browser.kill()
            browser.wait()
        if run.poll() is None:
            run.kill()
            run.wait()
        shutil.rmtree(profile, ignore_errors=True)


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    if not CHROMIUM:
        print("SKIPPED: browser test: chromium is not installed (apt-get install chromium)")
        return 77
    try:
        run(sys.argv[1], sys.argv[2])
    except AssertionError as e:
        print(f"browser test: FAIL: {e}")
        return 1
    print("browser test: PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
