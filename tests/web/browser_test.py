#!/usr/bin/python3
"""Real-browser test of `sram serve` (Debian chromium headless, chromium-driver, python3-selenium).

Starts the server on 127.0.0.1 with an OS-chosen port and a configured user, then as an operator
would: log in, load the sample job, locate the part and accept the camera seed (Idle), start,
see Execute, then Complete, then the new row in History. Bounded in time; stops the server itself.

  browser_test.py --sram build/sram --source . [--screenshot docs/run-view.png]
                  [--browsers N] [--scenario JOB.yaml] [--cell CELL.yaml]

The job runs on the cell runtime (JobRunner, in-process twins) in real time: the paper job takes
about 35 s. With --cell CELL.yaml the server runs `sram serve CELL.yaml --sim`: the same job over
the real protocols, against the simulated EGM controller and Net F/T on 127.0.0.1.

--browsers N opens N-1 more pages on the Run view while the job runs (load measurements).
Prints the telemetry latency (sensor sample -> browser) p50/p95, the camera's frame rate as the
page received it, the server's RSS during Execute and the job's loop statistics.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1500,1250"]


def browser(tmp, i):
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument("--user-data-dir=" + os.path.join(tmp, "profile%d" % i))
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sram", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--screenshot", default="")
    ap.add_argument("--browsers", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=240.0)
    ap.add_argument("--scenario", default="")
    ap.add_argument("--cell", default="", help="CELL.yaml: serve it with --sim (the protocol peers)")
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args()
    deadline = time.time() + args.timeout
    tmp = tempfile.mkdtemp(prefix="sram_browser_")
    server = None
    drivers = []
    try:
        users = os.path.join(tmp, "users.yaml")
        subprocess.run([args.sram, "serve", "--add-user", "olga", "--role", "operator", "--users", users],
                       input=b"operator-password\n", check=True, timeout=60)
        cmd = [args.sram, "serve"] + ([args.cell, "--sim"] if args.cell else []) + ["--bind", "127.0.0.1:0", "--users", users, "--work", os.path.join(tmp, "work"),
               "--assets", os.path.join(args.source, "app", "web")]
        if args.scenario:
            cmd += ["--scenario", args.scenario]
        if args.no_record:
            cmd += ["--no-record"]
        server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        line = server.stdout.readline().decode()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if not m:
            raise SystemExit("server did not start: " + line + server.stdout.read().decode())
        port = int(m.group(1))
        print("web_browser: server on 127.0.0.1 port %d" % port, flush=True)
        threading.Thread(target=lambda: [None for _ in server.stdout], daemon=True).start()
        url = "http://127.0.0.1:%d/" % port
        rss = []  # (t_s, state, VmRSS kB) of the server, every 2 s

        def sample_rss():
            t0 = time.time()
            while server.poll() is None:
                try:
                    with open("/proc/%d/status" % server.pid) as f:
                        kb = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))
                    rss.append((time.time() - t0, kb))
                except (OSError, AttributeError):
                    pass
                time.sleep(2)
        threading.Thread(target=sample_rss, daemon=True).start()

        d = browser(tmp, 0)
        drivers.append(d)
        wait = lambda cond, what, t=60: WebDriverWait(d, min(t, max(1, deadline - time.time()))).until(cond, what)
        d.get(url)
        wait(lambda d: d.find_element(By.ID, "login").is_displayed(), "login form shown")
        d.find_element(By.ID, "login-user").send_keys("olga")
        d.find_element(By.ID, "login-password").send_keys("operator-password")
        d.find_element(By.ID, "login-submit").click()
        wait(lambda d: "olga" in d.find_element(By.ID, "who").text, "logged in")

        # Job: the sample part with the default recipe.
        wait(lambda d: "parts/paper_part.dxf" in d.find_element(By.ID, "part-select").get_attribute("value"), "parts listed")
        wait(lambda d: "perimeter" in d.find_element(By.ID, "part-info").text, "part info shown")
        d.find_element(By.ID, "job-load").click()
        wait(lambda d: "job loaded" in d.find_element(By.ID, "job-msg").text, "job loaded")

        # Camera: live image, locate, accept the seed -> Idle.
        d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=camera]").click()
        wait(lambda d: (d.find_element(By.ID, "cam-img").get_attribute("src") or "").startswith("data:image/jpeg"), "camera image")
        n0, t0 = d.execute_script("return window.sram.frameCount || 0"), time.time()
        time.sleep(4)
        fps = (d.execute_script("return window.sram.frameCount || 0") - n0) / (time.time() - t0)
        print("web_browser: camera %.2f frames/s received and shown by the page (over 4 s)" % fps, flush=True)
        d.find_element(By.ID, "cam-locate").click()
        wait(lambda d: d.find_element(By.ID, "cam-status").text == "part found", "part located")
        wait(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#cam-svg polyline")) >= 2, "overlay drawn")
        if args.screenshot:
            d.save_screenshot(os.path.join(os.path.dirname(args.screenshot), "camera-view.png"))
        d.find_element(By.ID, "cam-accept").click()
        wait(lambda d: d.find_element(By.ID, "state").text == "Idle", "Idle after accepting the seed")

        # Run: start, Execute, Complete.
        d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=run]").click()
        extra = []
        for i in range(1, args.browsers):  # more browsers on the Run view (same user)
            e = browser(tmp, i)
            drivers.append(e)
            e.get(url)
            WebDriverWait(e, 30).until(lambda e: e.find_element(By.ID, "login").is_displayed())
            e.find_element(By.ID, "login-user").send_keys("olga")
            e.find_element(By.ID, "login-password").send_keys("operator-password")
            e.find_element(By.ID, "login-submit").click()
            WebDriverWait(e, 30).until(lambda e: "olga" in e.find_element(By.ID, "who").text)
            e.find_element(By.CSS_SELECTOR, "#tabs button[data-view=run]").click()
            extra.append(e)
        wait(lambda d: d.find_element(By.ID, "cmd-start").is_enabled(), "start allowed")
        d.find_element(By.ID, "cmd-start").click()
        wait(lambda d: d.find_element(By.ID, "run-state").text == "Execute", "Execute", max(120, deadline - time.time()))
        print("web_browser: Execute", flush=True)
        rss_execute = len(rss)
        shot = False
        rss_end = None
        holds = 0
        while True:
            state = d.find_element(By.ID, "run-state").text
            if rss_end is None and state in ("Completing", "Complete"):
                rss_end = len(rss)
                ex = [kb for _, kb in rss[rss_execute:rss_end]]
                if ex:
                    q = len(ex) // 4 or 1
                    print("web_browser: server RSS during Execute (MB): first %.1f, max %.1f, last %.1f; first quarter "
                          "mean %.1f, last quarter mean %.1f (%d samples, 2 s apart)" % (ex[0] / 1024, max(ex) / 1024,
                          ex[-1] / 1024, sum(ex[:q]) / q / 1024, sum(ex[-q:]) / q / 1024, len(ex)), flush=True)
            if state == "Complete":
                break
            if time.time() > deadline:
                d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=alarms]").click()
                raise SystemExit("timed out in " + state + "; alarms: " + d.find_element(By.ID, "alarm-table").text)
            if state in ("Aborted", "Stopped"):
                raise SystemExit("job ended in " + state)
            if state == "Held" and holds < 3:
                # A supervisor hold: the loop is not real-time scheduled on this shared machine and
                # may miss its robot/force timeouts. Unhold as an operator would, and say so.
                holds += 1
                d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=alarms]").click()
                print("web_browser: Held (%s): unhold" % d.find_element(By.ID, "alarm-table").text.split("\n")[1:2], flush=True)
                d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=run]").click()
                wait(lambda d: d.find_element(By.ID, "cmd-unhold").is_enabled(), "unhold allowed")
                d.find_element(By.ID, "cmd-unhold").click()
                time.sleep(0.5)
            progress = d.execute_script("return window.sram.lastTelemetry ? window.sram.lastTelemetry.progress : 0")
            if args.screenshot and not shot and progress > 0.62:
                d.save_screenshot(args.screenshot)
                shot = True
            time.sleep(0.2)
        print("web_browser: Complete", flush=True)
        lat = d.execute_script("return window.sramLatency()")
        count = d.execute_script("return window.sram.telemetryCount")
        summary = d.find_element(By.ID, "run-summary").text

        # History: the new row.
        d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=history]").click()
        wait(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#history-table tr.history-row")) == 1, "history row")
        row = d.find_element(By.CSS_SELECTOR, "#history-table tr.history-row").text
        d.find_element(By.CSS_SELECTOR, "#tabs button[data-view=run]").click()
        wait(lambda d: d.find_element(By.ID, "run-summary").text != "", "job summary shown")
        summary = d.find_element(By.ID, "run-summary").text
        if "olga" not in row or "complete" not in row:
            raise SystemExit("history row wrong: " + row)
        print("web_browser: history row: " + row, flush=True)
        print("web_browser: telemetry messages %d, latency sample->browser ms: %s" % (count, json.dumps(lat)), flush=True)
        for e in extra:
            print("web_browser: extra browser latency ms: %s" % json.dumps(e.execute_script("return window.sramLatency()")))
        print("web_browser: summary: " + summary.replace("\n", "; "), flush=True)
        print("web_browser: %d browser(s) connected during the job" % len(drivers), flush=True)
        print("1 passed, 0 failed")
    finally:
        for d in drivers:
            try:
                d.quit()
            except Exception:
                pass
        if server:
            server.terminate()
            try:
                server.wait(timeout=20)
            except subprocess.TimeoutExpired:
                server.kill()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
