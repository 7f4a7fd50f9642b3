#!/usr/bin/python3
"""One simulated job through `sram serve` with no browser connected (HTTP API only): prints the
job's loop statistics (cycle compute time, wake-up lateness). Compare with browser_test.py
--browsers 5, which prints the same summary line with five pages open on the Run view.

  measure_loop.py --sram build/sram [--speed 1] [--scenario YAML]
"""
import argparse
import json
import re
import subprocess
import tempfile
import time
import urllib.error
import urllib.request


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sram", required=True)
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--scenario", default="")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="sram_loop_")
    cmd = [args.sram, "serve", "--bind", "127.0.0.1:0", "--work", work, "--speed", str(args.speed), "--no-record"]
    if args.scenario:
        cmd += ["--scenario", args.scenario]
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)/", server.stdout.readline().decode()).group(1))
        base = "http://127.0.0.1:%d" % port

        def call(method, path, body=None, csrf=""):
            req = urllib.request.Request(base + path, method=method, data=None if body is None else json.dumps(body).encode(),
                                         headers={"Content-Type": "application/json", "X-CSRF-Token": csrf})
            with urllib.request.urlopen(req, timeout=60) as f:
                return json.loads(f.read())
        csrf = call("GET", "/api/session")["csrf"]
        call("POST", "/api/job/load", {"part": "parts/paper_part.dxf"}, csrf)
        for _ in range(60):  # the first camera frame
            time.sleep(1)
            try:
                if call("POST", "/api/camera/locate", {}, csrf)["status"] == "found":
                    break
            except urllib.error.HTTPError:
                pass
        call("POST", "/api/camera/accept", {}, csrf)
        call("POST", "/api/command", {"name": "start", "id": "measure-1"}, csrf)
        deadline = time.time() + 3600
        while time.time() < deadline:
            st = call("GET", "/api/status")["status"]
            if st["state"] in ("Complete", "Aborted", "Stopped"):
                break
            time.sleep(1)
        s = st["summary"]
        print("measure_loop: state %s, %d cycles at %s Hz, compute us %s, wake-up late us %s" % (
            st["state"], s["loop_cycles"], s["loop_rate_hz"], json.dumps(s["loop_compute_us"]),
            json.dumps(s["loop_wake_late_us"])))
    finally:
        server.terminate()
        server.wait(timeout=20)


if __name__ == "__main__":
    main()
