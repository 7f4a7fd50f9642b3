#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/<target>/ from the repository's sample files:
each sample whole, truncated, and with a few values broken (NaN, huge, negative, wrong type).
Run from anywhere; it rewrites the seed files it owns (seed_*) and leaves regression inputs alone."""
import pathlib, re

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "tests" / "fuzz" / "corpus"


def put(target, name, data):
    d = OUT / target
    d.mkdir(parents=True, exist_ok=True)
    (d / ("seed_" + name)).write_bytes(data if isinstance(data, bytes) else data.encode())


def variants(target, stem, text, prefix=b""):
    raw = text.encode() if isinstance(text, str) else text
    put(target, stem, prefix + raw)
    put(target, stem + "_half", prefix + raw[: len(raw) // 2])
    put(target, stem + "_crlf", prefix + raw.replace(b"\n", b"\r\n"))
    nums = [m for m in re.finditer(rb"-?\d+\.?\d*", raw)]
    for k, bad in enumerate([b"nan", b"1e308", b"-7", b"x", b"0"]):
        if not nums:
            break
        m = nums[(k * 7 + 3) % len(nums)]
        put(target, f"{stem}_mut{k}", prefix + raw[: m.start()] + bad + raw[m.end():])


DXF_SHAPES = """  0
SECTION
  2
HEADER
  9
$INSUNITS
 70
4
  0
ENDSEC
  0
SECTION
  2
ENTITIES
  0
LWPOLYLINE
  8
0
 90
4
 70
1
 10
0
 20
0
 42
0.4142135623730951
 10
50
 20
0
 10
50
 20
30
 42
-0.2
 10
0
 20
30
  0
ELLIPSE
  8
0
 10
100
 20
15
 30
0
 11
20
 21
0
 31
0
 40
0.5
 41
0
 42
6.283185307179586
  0
SPLINE
  8
0
 70
11
 71
2
 72
10
 73
7
 40
0
 40
0
 40
0
 40
0.25
 40
0.5
 40
0.5
 40
0.75
 40
1
 40
1
 40
1
 10
200
 20
0
 10
220
 20
0
 10
220
 20
20
 10
200
 20
20
 10
180
 20
20
 10
180
 20
0
 10
200
 20
0
  0
POLYLINE
  8
0
 66
1
 70
1
  0
VERTEX
 10
300
 20
0
 42
1
  0
VERTEX
 10
320
 20
0
  0
SEQEND
  0
ENDSEC
  0
EOF
"""


def main():
    for f in sorted((ROOT / "data" / "parts").glob("*.dxf")):
        variants("dxf", f.stem, f.read_bytes())
    variants("dxf", "shapes", DXF_SHAPES)
    for f in sorted((ROOT / "data" / "scenarios").glob("*.yaml")):
        variants("scenario", f.stem, f.read_bytes())
    # Overrides after a NUL byte, one per line.
    put("scenario", "paper_set", (ROOT / "data/scenarios/paper.yaml").read_bytes()
        + b"\0truth.rho=[1,2,3,4]\nsram.rate_hz=50\ntool.diameter_mm=nan\n")
    for f in sorted((ROOT / "data" / "cameras").glob("*.yaml")):
        variants("camera_yaml", f.stem, f.read_bytes())
    variants("camera_yaml", "sample_sensor", (ROOT / "data/datasets/sample/cam0/sensor.yaml").read_bytes())
    obs = "# lap 1\nt_s,x_mm,y_mm,nx,ny,force_N\n0.04,10,20,1,0,2.5\n0.08,10.5,20,0.6,-0.8,3\n\n0.12,11,20.25,0,1,0\n"
    variants("observations_csv", "obs", obs)
    variants("observations_csv", "obs_no_t", "x_mm,y_mm,nx,ny,force_N\n1.5,-2,0,1,3.25\n 4 , 5 ,0.6,-0.8, 0\n")
    sample = ROOT / "data" / "datasets" / "sample"
    streams = ["cam0", "ft0", "robot0", "path", "groundtruth"]
    for i, s in enumerate(streams):
        lines = (sample / s / "data.csv").read_bytes().split(b"\n")[:25]
        variants("dataset", s, b"\n".join(lines) + b"\n", prefix=bytes([i]))
    variants("dataset", "dataset_yaml", (sample / "dataset.yaml").read_bytes(), prefix=bytes([5]))
    for f in sorted((ROOT / "data" / "cells").glob("*.yaml")):
        variants("cell_yaml", f.stem, f.read_bytes())
    put("cell_yaml", "drivers", "robot: {driver: sim}\nforce_sensor: {driver: sim, rate_hz: 500}\n"
        "camera: {driver: files, device: imgs}\nsafety: {force_max_N: 25}\n")
    for f in sorted((ROOT / "data" / "jobs").glob("*.yaml")):
        variants("job_yaml", f.stem, f.read_bytes())
        put("job_yaml", f.stem + "_set", f.read_bytes() + b"\0part.index=1\ntool.diameter_mm=20\nprior.source=config\n")
    web_seeds()


WEB_HEAD = "Host: 127.0.0.1:8080\r\nOrigin: http://127.0.0.1:8080\r\nX-CSRF-Token: {{csrf}}\r\n"


def web_post(path, body, ctype="application/json", extra=""):
    body = body.encode() if isinstance(body, str) else body
    head = (f"POST {path} HTTP/1.1\r\n{WEB_HEAD}{extra}Content-Type: {ctype}\r\n"
            f"Content-Length: {len(body)}\r\n\r\n")
    return head.encode() + body


def multipart(fields):
    b = "----sramfuzz"
    out = b""
    for name, filename, content in fields:
        disp = f'form-data; name="{name}"' + (f'; filename="{filename}"' if filename else "")
        out += f"--{b}\r\nContent-Disposition: {disp}\r\n\r\n".encode() + content.encode() + b"\r\n"
    return out + f"--{b}--\r\n".encode(), f"multipart/form-data; boundary={b}"


def web_seeds():
    """Raw HTTP requests for fuzz_web ("{{csrf}}" is replaced by the session's token)."""
    for path in ["/api/session", "/api/status", "/api/alarms", "/api/history", "/api/history.csv", "/api/audit",
                 "/api/parts", "/api/parts/info?file=parts/square.dxf", "/api/recipe/fields", "/api/recipes",
                 "/files/", "/files/../../etc/passwd", "/static/app.js", "/"]:
        name = re.sub(r"[^a-z0-9]+", "_", path.lower()).strip("_") or "index"
        put("web", "get_" + name, f"GET {path} HTTP/1.1\r\n{WEB_HEAD}Cookie: a=1; sram_session=abc\r\n\r\n")
    posts = {
        "alarms_ack": ("/api/alarms/ack", '{"id": 1}'),
        "recipe_validate": ("/api/recipe/validate", '{"recipe": {"tool.diameter_mm": 12, "process.force_desired_N": "3"}}'),
        "recipes": ("/api/recipes", '{"name": "r1", "recipe": {"tool.diameter_mm": 11.1125}}'),
        "job_load": ("/api/job/load", '{"part": "parts/square.dxf", "part_index": 0, "recipe": {"tool.diameter_mm": 12}}'),
        "job_load_saved": ("/api/job/load", '{"part": "uploads/x.dxf", "recipe_name": "r1"}'),
        "locate": ("/api/camera/locate", ""),
        "accept": ("/api/camera/accept", '{"candidate": 0}'),
        "scene": ("/api/camera/scene", '{"scene": "empty"}'),
        "command": ("/api/command", '{"name": "reset", "id": "c1"}'),
        "fault": ("/api/sim/fault", '{"code": "force"}'),
        "tare": ("/api/calibration/tare", ""),
        "logout": ("/api/logout", ""),
    }
    for name, (path, body) in posts.items():
        put("web", "post_" + name, web_post(path, body))
    put("web", "post_chunked", (f"POST /api/command HTTP/1.1\r\n{WEB_HEAD}Transfer-Encoding: chunked\r\n\r\n"
                                "1a\r\n{\"name\": \"stop\", \"id\": \"c2\"}\r\n0\r\n\r\n").encode())
    put("web", "post_cross_origin", web_post("/api/command", '{"name": "stop", "id": "x"}',
                                             extra="Sec-Fetch-Site: cross-site\r\n").replace(b"Origin: http", b"Origin: https"))
    dxf = (ROOT / "data/parts/paper_part.dxf").read_text()[:3000] if (ROOT / "data/parts/paper_part.dxf").exists() else ""
    body, ctype = multipart([("file", "part.dxf", dxf)])
    put("web", "upload_part", web_post("/api/parts/upload", body, ctype))
    body, ctype = multipart([("log", "k.csv", "interference_mm,force_N\n0.1,2.0\n0.2,4.1\n0.3,6.0\n0.4,8.2\n")])
    put("web", "upload_stiffness", web_post("/api/calibration/stiffness", body, ctype))
    body, ctype = multipart([("a", "v1.png", "\x89PNG\r\n"), ("b", "v2.jpg", "\xff\xd8\xff"), ("table", "t.png", "x")])
    put("web", "upload_camera", web_post("/api/calibration/camera?board=9x6&square=25", body, ctype))


if __name__ == "__main__":
    main()
