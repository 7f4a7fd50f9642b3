#!/usr/bin/python3
"""One job through `sram serve` (the cell runtime, in real time) driven over the HTTP API, with N
Server-Sent-Event clients reading /api/events the whole time (no browser). Prints the job's
control-loop statistics from its summary (cycle compute time, jitter, deadline misses), the
telemetry latency the first SSE client saw (sensor sample -> received, both on this machine's
CLOCK_MONOTONIC) and the server's RSS during Execute (sampled every 2 s).

  measure_loop.py --sram build/sram [--clients 5] [--scenario JOB.yaml] [--repeat 2]

--repeat R alternates R runs with 0 clients and R runs with --clients (side by side on the same
machine load).
"""
import argparse
import json
import re
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


def sse_client(base, stop, lat, first):
    req = urllib.request.Request(base + "/api/events")
    with urllib.request.urlopen(req, timeout=30) as f:
        event = ""
        for raw in f:
            if stop.is_set():
                return
            line = raw.decode(errors="replace").rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: ") and event == "telemetry" and first:
                now = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
                lat.append((now - json.loads(line[6:])["sample_mono_ns"]) * 1e-6)


def pct(a, q):
    a = sorted(a)
    return a[min(len(a) - 1, int(q * len(a)))] if a else float("nan")


def one_job(args, clients):
    work = tempfile.mkdtemp(prefix="sram_loop_")
    cmd = [args.sram, "serve", "--bind", "127.0.0.1:0", "--work", work, "--no-record"]
    if args.scenario:
        cmd += ["--scenario", args.scenario]
    server = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    stop = threading.Event()
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)/", server.stdout.readline().decode()).group(1))
        threading.Thread(target=lambda: [None for _ in server.stdout], daemon=True).start()
        base = "http://127.0.0.1:%d" % port

        def call(method, path, body=None, csrf=""):
            req = urllib.request.Request(base + path, method=method, data=None if body is None else json.dumps(body).encode(),
                                         headers={"Content-Type": "application/json", "X-CSRF-Token": csrf})
            with urllib.request.urlopen(req, timeout=60) as f:
                return json.loads(f.read())
        lat = []
        for i in range(clients):
            threading.Thread(target=sse_client, args=(base, stop, lat, i == 0), daemon=True).start()
        csrf = call("GET", "/api/session")["csrf"]
        call("POST", "/api/job/load", {"part": "parts/paper_part.dxf"}, csrf)
        for _ in range(60):  # the first camera frame
            time.sleep(0.5)
            try:
                if call("POST", "/api/camera/locate", {}, csrf)["status"] == "found":
                    break
            except urllib.error.HTTPError:
                pass
        call("POST", "/api/camera/accept", {}, csrf)
        call("POST", "/api/command", {"name": "start", "id": "measure-1"}, csrf)
        rss = []
        holds = []  # a supervisor hold (the loaded machine): logged, then unheld as an operator would
        deadline = time.time() + 4 * 3600
        while time.time() < deadline:
            st = call("GET", "/api/status")["status"]
            if st["state"] == "Execute":
                rss.append(rss_kb(server.pid))
            if st["state"] == "Held":
                active = [a for a in call("GET", "/api/alarms") if a.get("effect") == "hold"]
                cause = max(active, key=lambda a: a["id"])["cause"] if active else "?"
                holds.append(cause)
                print("measure_loop: Held (%s): unhold" % cause, flush=True)
                call("POST", "/api/command", {"name": "unhold", "id": "unhold-%d" % len(holds)}, csrf)
            if st["state"] in ("Complete", "Aborted", "Stopped"):
                break
            time.sleep(2)
        for _ in range(100):
            s = call("GET", "/api/status")["status"]["summary"]
            if s:
                break
            time.sleep(0.2)
        if not s:
            alarms = call("GET", "/api/alarms")
            print("measure_loop: %d SSE clients: the job ended in %s with no summary; alarms: %s" % (
                clients, st["state"], "; ".join(a["cause"] for a in alarms)), flush=True)
            return
        loop = s.get("loop", {})
        q = max(1, len(rss) // 4)
        print("measure_loop: %d SSE clients: state %s, %s cycles, compute us median %.1f p99 %.1f max %.1f, jitter us p99 %.0f, "
              "deadline misses %s; latency ms (client 1) n %d p50 %.1f p95 %.1f; RSS MB during Execute: first %.1f max %.1f "
              "last %.1f, first-quarter mean %.1f, last-quarter mean %.1f (%d samples); %d holds" % (
                  clients, st["state"], loop.get("cycles"), loop.get("cycle_us", {}).get("median", float("nan")),
                  loop.get("cycle_us", {}).get("p99", float("nan")), loop.get("cycle_us", {}).get("max", float("nan")),
                  loop.get("jitter_us_p99") or float("nan"), loop.get("deadline_misses"), len(lat), pct(lat, 0.5),
                  pct(lat, 0.95), rss[0] / 1024 if rss else 0, max(rss) / 1024 if rss else 0, rss[-1] / 1024 if rss else 0,
                  sum(rss[:q]) / q / 1024 if rss else 0, sum(rss[-q:]) / q / 1024 if rss else 0, len(rss), len(holds)), flush=True)
        if args.rss_log:
            with open(args.rss_log, "w") as f:
                f.write("\n".join(str(k) for k in rss) + "\n")
    finally:
        stop.set()
        server.terminate()
        server.wait(timeout=30)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sram", required=True)
    ap.add_argument("--clients", type=int, default=0)
    ap.add_argument("--scenario", default="")
    ap.add_argument("--repeat", type=int, default=0)
    ap.add_argument("--rss-log", default="", help="write the RSS samples (kB, 2 s apart) to this file")
    args = ap.parse_args()
    if args.repeat:
        for _ in range(args.repeat):
            one_job(args, 0)
            one_job(args, args.clients)
    else:
        one_job(args, args.clients)


if __name__ == "__main__":
    main()
