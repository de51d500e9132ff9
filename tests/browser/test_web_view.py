#!/usr/bin/python3
"""Browser test of the live web view (web/, served by `easyreg serve --ui-port`).

Runs a real server, a simulated headset streaming to it and headless Chromium showing the
page, and checks what a user sees: the state turns TRACKING right after registration, the
overlay refreshes, the plots fill, Pause/Resume, a click on the anatomy sets the region,
Snapshot, the page's token path, and the token rule beyond loopback. Offline; standard
library + selenium (Debian: python3-selenium, chromium, chromium-driver).

  /usr/bin/python3 tests/browser/test_web_view.py --easyreg BUILD/apps/easyreg \
      --model data/spine_lumbar_L1-L5_vhm.ply --scenario data/scenarios/moving.json --artifacts DIR

Every check prints what it measured. Exit 0 when all pass, 1 otherwise; the processes it
started are stopped in every case.
"""

import argparse
import base64
import ctypes
import importlib.util
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
TOKEN = "s3cret-token"


class Failure(Exception):
    """A check failed: the later steps depend on it, so the test stops there."""


def check(ok, what, measured):
    print(("PASS " if ok else "FAIL ") + what + ": " + str(measured), flush=True)
    if not ok:
        raise Failure(what)


def require_tools():
    """Fail loudly, naming the Debian package, rather than with a selenium traceback."""
    missing = []
    if importlib.util.find_spec("selenium") is None:
        missing.append("python3-selenium (python module selenium)")
    if not os.access(CHROMIUM, os.X_OK):
        missing.append("chromium (" + CHROMIUM + ")")
    if not os.access(CHROMEDRIVER, os.X_OK):
        missing.append("chromium-driver (" + CHROMEDRIVER + ")")
    if missing:
        print("FAIL the browser test needs: " + ", ".join(missing) +
              "; install with: apt-get install python3-selenium chromium chromium-driver", flush=True)
        sys.exit(1)


# ---------------------------------------------------------------- processes

_libc = ctypes.CDLL(None, use_errno=True)
PR_SET_PDEATHSIG = 1


def _die_with_parent():
    # In the child: if this test is killed outright (SIGKILL, no finally), its servers go too.
    _libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class Processes:
    """The processes this test started, each with its log file, stopped by stop_all()."""

    def __init__(self):
        self.running = []

    def start(self, name, argv, log_path):
        print("start " + name + ": " + " ".join(argv) + "  (log " + log_path + ")", flush=True)
        log = open(log_path, "wb")
        proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                preexec_fn=_die_with_parent)
        proc.name, proc.log_path = name, log_path
        log.close()  # the child has its own copy
        self.running.append(proc)
        return proc

    def stop(self, proc):
        if proc.poll() is None:
            proc.terminate()  # serve shuts down cleanly on SIGTERM
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc in self.running:
            self.running.remove(proc)
        print("stopped " + proc.name + " (exit " + str(proc.returncode) + ")", flush=True)

    def stop_all(self):
        for proc in reversed(list(self.running)):
            self.stop(proc)


def log_tail(path, lines=20):
    try:
        with open(path, "rb") as f:
            return b"".join(f.readlines()[-lines:]).decode(errors="replace")
    except OSError:
        return ""


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---------------------------------------------------------------- HTTP

def http_get(url, headers=None, timeout=3):
    """(status, body bytes); an HTTP error status is an answer too. Raises when unreachable."""
    request = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=timeout) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def content_type(url):
    with urllib.request.urlopen(url, timeout=3) as response:
        return response.headers.get("Content-Type", "")


def wait_for_server(proc, url, timeout_s=30):
    """Until GET url answers 200 (the server prepares the model before it listens)."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if proc.poll() is not None:
            check(False, proc.name + " started", "exited with " + str(proc.returncode) + "\n" + log_tail(proc.log_path))
        try:
            status, body = http_get(url, timeout=1)
            if status == 200:
                return json.loads(body)
        except (OSError, ValueError):
            pass
        time.sleep(0.2)
    check(False, proc.name + " answers " + url, "no answer in " + str(timeout_s) + " s\n" + log_tail(proc.log_path))


# ---------------------------------------------------------------- browser

def start_browser(artifacts):
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                 "--disable-dev-shm-usage",  # containers have a small /dev/shm
                 # offline: no update checks, sync or other background requests
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--disable-default-apps", "--hide-scrollbars"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    service = Service(CHROMEDRIVER, log_path=os.path.join(artifacts, "chromedriver.log"),
                      popen_kw={"preexec_fn": _die_with_parent})
    return webdriver.Chrome(service=service, options=options)


def js(driver, expression):
    return driver.execute_script("return " + expression)


def wait_until(condition, timeout_s, interval_s=0.05):
    """The first truthy value of condition() within timeout_s, else None."""
    deadline = time.time() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.time() >= deadline:
            return None
        time.sleep(interval_s)


def events_named(driver, name):
    return js(driver, "(window.easyreg ? window.easyreg.events : [])"
                      ".filter(e => e.event && e.event.event === %s)" % json.dumps(name))


def page_screenshot(driver, path):
    """The whole page, also below the window's fold (CDP: selenium's own is the viewport)."""
    size = driver.execute_cdp_cmd("Page.getLayoutMetrics", {})["cssContentSize"]
    shot = driver.execute_cdp_cmd("Page.captureScreenshot", {
        "format": "png", "captureBeyondViewport": True,
        "clip": {"x": 0, "y": 0, "width": size["width"], "height": size["height"], "scale": 1}})
    with open(path, "wb") as f:
        f.write(base64.b64decode(shot["data"]))


def save_console(driver, artifacts):
    """The page's console into the artifacts; returns its uncaught errors (bugs of app.js)."""
    try:
        entries = driver.get_log("browser")
    except Exception as error:  # the browser may be gone already
        print("could not read the browser console: " + str(error))
        return []
    with open(os.path.join(artifacts, "browser-console.log"), "w") as f:
        for e in entries:
            f.write("%s %s %s\n" % (e.get("timestamp"), e.get("level"), e.get("message")))
    return [e["message"] for e in entries if "Uncaught" in e.get("message", "")]


# ---------------------------------------------------------------- steps

def step_page_loads(driver, ui):
    """2: the page, its script and its stylesheet arrive with types the browser accepts (it
    drops a stylesheet that is not text/css), and the script polls the server."""
    for path, want in (("/", "text/html"), ("/app.js", "javascript"), ("/style.css", "text/css")):
        got = content_type(ui + path)
        check(want in got.split(";")[0], "GET %s is served as %s" % (path, want), repr(got))
    driver.get(ui + "/")
    polls = wait_until(lambda: js(driver, "window.easyreg && window.easyreg.connection") == "ok", 10, 0.1)
    check(bool(polls), "the page loaded and polls the server", js(driver, "window.easyreg && window.easyreg.connection"))
    background = js(driver, "getComputedStyle(document.body).backgroundColor")
    check(background == "rgb(13, 17, 23)", "the stylesheet applies (the page's dark background)", background)


def step_tracking_after_registration(driver, headset, measured):
    """4: the page shows TRACKING within 2 s of the server's `registered` event."""
    def registered_or_failed():  # a headset that failed will not register anything: say so now
        return "failed" if headset.poll() not in (None, 0) else events_named(driver, "registered")

    registered = wait_until(registered_or_failed, 60, 0.1)
    if registered == "failed":
        check(False, "the simulated headset streams", "exited with %d\n%s" % (headset.returncode, log_tail(headset.log_path)))
    check(bool(registered), "a registered event reached the page within 60 s",
          "%d registered events" % len(registered or []))
    wall_ms = registered[0]["wall_ms"]

    def tracking_seen():  # (ms since the event,) when #state says TRACKING: a tuple is truthy even at 0 ms
        text = driver.find_element("id", "state").text.strip()
        return text == "TRACKING" and (time.time() * 1000 - wall_ms,)

    seen = wait_until(tracking_seen, max(0.0, (wall_ms + 2000) / 1000 - time.time()))
    if not seen:
        text = driver.find_element("id", "state").text
        check(False, "#state shows TRACKING within 2 s of registration",
              "not after %.0f ms (shows %r)" % (time.time() * 1000 - wall_ms, text))
    delay_ms = seen[0]
    measured["registered_to_tracking_ms"] = round(delay_ms)
    check(delay_ms <= 2000, "#state shows TRACKING within 2 s of registration", "%.0f ms" % delay_ms)


def step_overlay_refreshes(driver, artifacts, measured):
    """5: the overlay image changes and keeps loading."""
    overlay = driver.find_element("id", "overlay")
    # Compare two frames, not the placeholder with the first frame.
    first_load = wait_until(lambda: js(driver, "window.easyreg.overlayLoads") > 0, 5)
    check(bool(first_load), "an overlay image loaded", "%d loads" % js(driver, "window.easyreg.overlayLoads"))
    loads_before = js(driver, "window.easyreg.overlayLoads")
    first = overlay.screenshot_as_png
    time.sleep(0.5)
    second = overlay.screenshot_as_png
    loads_after = js(driver, "window.easyreg.overlayLoads")
    for name, png in (("web-view-overlay-1.png", first), ("web-view-overlay-2.png", second)):
        with open(os.path.join(artifacts, name), "wb") as f:
            f.write(png)
    page_screenshot(driver, os.path.join(artifacts, "web-view.png"))
    measured["overlay_loads_in_0_5_s"] = loads_after - loads_before
    check(first != second, "two overlay screenshots 0.5 s apart differ",
          "%d and %d PNG bytes, %s" % (len(first), len(second), "different" if first != second else "identical"))
    check(loads_after > loads_before, "overlayLoads increased", "%d -> %d" % (loads_before, loads_after))


def step_latency_points(driver, measured):
    """6: the latency plot has data."""
    with_latency = "window.easyreg.points.filter(p => p.latency_ms != null).length"
    wait_until(lambda: js(driver, with_latency) > 10, 3)
    count = js(driver, with_latency)
    measured["latency_points"] = count
    check(count > 10, "more than 10 points with a latency", count)


def step_pause_resume(driver, measured):
    """7: Pause turns the reason to paused and the button to Resume; Resume tracks again."""
    button = driver.find_element("id", "btn-pause")
    t0 = time.time()
    button.click()
    paused = wait_until(lambda: js(driver, "window.easyreg.reason") == "paused"
                        and button.text.strip() == "Resume", 2)
    measured["pause_ms"] = round((time.time() - t0) * 1000)
    check(bool(paused), "after Pause: reason paused and the button says Resume within 2 s",
          "reason %r, button %r, %d ms" % (js(driver, "window.easyreg.reason"), button.text, measured["pause_ms"]))
    t0 = time.time()
    button.click()
    tracking = wait_until(lambda: js(driver, "window.easyreg.state") == "TRACKING"
                          and js(driver, "window.easyreg.paused") is False, 3)
    measured["resume_to_tracking_ms"] = round((time.time() - t0) * 1000)
    check(bool(tracking), "after Resume: TRACKING again within 3 s",
          "state %r, button %r, %d ms" % (js(driver, "window.easyreg.state"), button.text,
                                          measured["resume_to_tracking_ms"]))


def model_pixel(ui, driver):
    """Where the model's centre is in the AHAT image now, from the server itself."""
    since = js(driver, "window.easyreg.latest ? window.easyreg.latest.next : 0") or 0
    status, body = http_get(ui + "/api/state?since=%d" % since)
    return json.loads(body).get("model_pixel") if status == 200 else None


def step_click_region(driver, ui, info, measured):
    """8: a click on the anatomy in the overlay sets the region there."""
    from selenium.webdriver.common.action_chains import ActionChains

    pixel = wait_until(lambda: model_pixel(ui, driver), 3, 0.1)
    check(bool(pixel), "/api/state has a model_pixel", pixel)
    width, height = info["image"]["width"], info["image"]["height"]
    overlay = driver.find_element("id", "overlay")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", overlay)
    # The element's box and its in-view centre (selenium 4.8's offsets start there: the
    # centre of the part inside the viewport), in CSS pixels.
    box = driver.execute_script("""
        const r = arguments[0].getBoundingClientRect();
        const left = Math.max(r.left, 0), right = Math.min(r.right, innerWidth);
        const top = Math.max(r.top, 0), bottom = Math.min(r.bottom, innerHeight);
        return [r.left, r.top, r.width, r.height, (left + right) / 2, (top + bottom) / 2];""", overlay)
    left, top, shown_w, shown_h, centre_x, centre_y = box
    dx = round(left + (pixel[0] + 0.5) * shown_w / width - centre_x)
    dy = round(top + (pixel[1] + 0.5) * shown_h / height - centre_y)
    before = max([e["id"] for e in events_named(driver, "roi_set")] or [0])  # the simulator sets one too
    driver.execute_script("window.easyreg.lastRoi = null; window.easyreg.lastClick = null")
    t0 = time.time()
    ActionChains(driver).move_to_element_with_offset(overlay, dx, dy).click().perform()
    roi = wait_until(lambda: js(driver, "window.easyreg.lastRoi"), 3)
    sent = js(driver, "window.easyreg.lastClick") or {}
    measured["roi_pixel_error_px"] = round(math.hypot(sent.get("u", 1e9) - pixel[0], sent.get("v", 1e9) - pixel[1]), 1)
    check(measured["roi_pixel_error_px"] <= 2, "the page maps the click to the image pixel",
          "model_pixel (%.1f, %.1f) on a %.0fx%.0f element -> offset (%d, %d) from its centre -> page sent %s"
          % (pixel[0], pixel[1], shown_w, shown_h, dx, dy, json.dumps(sent)))
    check(bool(roi and roi.get("ok")), "the click set the region (lastRoi.ok)", json.dumps(roi))
    acked = wait_until(lambda: [e for e in events_named(driver, "roi_set") if e["id"] > before],
                       max(0.0, t0 + 3 - time.time()))
    measured["roi_ack_ms"] = round((time.time() - t0) * 1000)
    check(bool(acked), "a roi_set event within 3 s of the click",
          "%s after %d ms" % (json.dumps(acked[0]["event"]) if acked else "none", measured["roi_ack_ms"]))


def step_snapshot(driver, measured):
    """9: Snapshot is acknowledged as a command event."""
    t0 = time.time()
    driver.find_element("id", "btn-snapshot").click()
    snap = wait_until(lambda: [e for e in events_named(driver, "command") if e["event"].get("command") == "snapshot"], 3)
    measured["snapshot_ack_ms"] = round((time.time() - t0) * 1000)
    check(bool(snap), "a command event with command snapshot within 3 s", "%d ms" % measured["snapshot_ack_ms"])


def step_token(args, procs, driver, measured):
    """10: beyond loopback every request needs the token; the page itself works with it and
    says so when the server goes away."""
    port, ui_port = free_port(), free_port()
    server = procs.start("serve (token)", [args.easyreg, "serve", "--model", args.model, "--port", str(port),
                                           "--ui-port", str(ui_port), "--ui-bind", "0.0.0.0", "--token", TOKEN],
                         os.path.join(args.artifacts, "serve-token.log"))
    ui = "http://127.0.0.1:%d" % ui_port
    wait_for_server(server, ui + "/api/info?token=" + TOKEN)
    answers = {
        "GET /api/info without a token": (http_get(ui + "/api/info")[0], 401),
        "GET /api/info with Bearer wrong": (http_get(ui + "/api/info", {"Authorization": "Bearer wrong"})[0], 401),
        "GET /api/info?token=" + TOKEN: (http_get(ui + "/api/info?token=" + TOKEN)[0], 200),
        "GET /api/info with Bearer " + TOKEN: (http_get(ui + "/api/info", {"Authorization": "Bearer " + TOKEN})[0], 200),
        "GET / without a token": (http_get(ui + "/")[0], 401),
        "GET /app.js?token=" + TOKEN: (http_get(ui + "/app.js?token=" + TOKEN)[0], 200),
    }
    measured["token_statuses"] = {what: got for what, (got, _) in answers.items()}
    for what, (got, want) in answers.items():
        check(got == want, what + " -> " + str(want), got)

    driver.get(ui + "/?token=" + TOKEN)
    ok = wait_until(lambda: js(driver, "window.easyreg && window.easyreg.connection") == "ok", 5, 0.1)
    check(bool(ok), "the page opened with ?token= talks to the server", js(driver, "window.easyreg && window.easyreg.connection"))

    procs.stop(server)
    t0 = time.time()
    gone = wait_until(lambda: driver.find_element("id", "connection").text.strip() == "server unreachable", 6, 0.1)
    measured["unreachable_shown_ms"] = round((time.time() - t0) * 1000)
    check(bool(gone), "the page says 'server unreachable' when the server stops",
          "%r after %d ms" % (driver.find_element("id", "connection").text, measured["unreachable_shown_ms"]))


# ---------------------------------------------------------------- main

def run(args, procs, measured):
    port, ui_port = free_port(), free_port()
    server = procs.start("serve", [args.easyreg, "serve", "--model", args.model, "--port", str(port),
                                   "--ui-port", str(ui_port)], os.path.join(args.artifacts, "serve.log"))
    ui = "http://127.0.0.1:%d" % ui_port
    info = wait_for_server(server, ui + "/api/info")
    check(isinstance(info.get("image"), dict), "/api/info answers", json.dumps(info))

    driver = start_browser(args.artifacts)
    try:
        step_page_loads(driver, ui)

        headset = procs.start("simulate", [args.easyreg, "simulate", "--model", args.model, "--scenario", args.scenario,
                                           # the classic sensor model: the page is tested, not the sensor, and
                                           # the realistic one's motion blur doubles the 900 frames' render time
                                           "--frames", "900", "--sensor", "classic", "--connect", "127.0.0.1:%d" % port,
                                           "--json", os.path.join(args.artifacts, "report.json")],
                              os.path.join(args.artifacts, "simulate.log"))
        step_tracking_after_registration(driver, headset, measured)
        step_overlay_refreshes(driver, args.artifacts, measured)
        step_latency_points(driver, measured)
        step_pause_resume(driver, measured)
        step_click_region(driver, ui, info, measured)
        step_snapshot(driver, measured)
        page_screenshot(driver, os.path.join(args.artifacts, "web-view-region.png"))

        procs.stop(headset)
        procs.stop(server)
        step_token(args, procs, driver, measured)
    finally:
        uncaught = save_console(driver, args.artifacts)
        driver.quit()
    check(not uncaught, "no uncaught JavaScript errors in the page's console", uncaught[:3] or "none")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--easyreg", required=True, help="the easyreg executable")
    parser.add_argument("--model", required=True)
    parser.add_argument("--scenario", required=True)
    parser.add_argument("--artifacts", required=True, help="folder for logs and screenshots")
    args = parser.parse_args()
    require_tools()
    os.makedirs(args.artifacts, exist_ok=True)
    # SIGTERM (a CTest timeout, a CI stop) ends through the finally below, which stops the servers.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    procs = Processes()
    measured = {}
    started = time.time()
    failed = True
    try:
        run(args, procs, measured)
        failed = False
    except Failure:
        pass
    except Exception as error:  # selenium or the OS: say what, still clean up
        print("FAIL unexpected %s: %s" % (type(error).__name__, error), flush=True)
    finally:
        procs.stop_all()
    measured["total_s"] = round(time.time() - started, 1)
    measured["passed"] = not failed
    print(json.dumps(measured, sort_keys=True), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
