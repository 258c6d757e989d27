#!/usr/bin/env python3
"""Load and soak: a realistic mix against hexguard on loopback, bounded in time, with wrk.

    cargo build --release
    python3 benches/soak.py [--duration 60] [--bin target/release/hexguard]
                            [--replicas 2 --database postgres://...]   # nginx in front
                            [--routes kinematics,check-60k] [--fail-on-error]

One wrk per route, all at once, for the duration:
  kinematics  POST /v1/kinematics/inverse, one pose (2 connections)
  check-60k   POST /v1/check, TC1 (60 001 samples) on the 6x3 with its top assembly (2)
  csv         POST /v1/check, the hard-landing console export (3 001 rows, CSV) (1)
  recorded    POST /v1/check with "record": true, 5 s at 1 kHz (1)
  jobs        POST /v1/checks, 10 s at 1 kHz, one every 250 ms (1)
Prints per route: requests, throughput, p50/p99/max latency, 2xx/4xx/5xx and socket
errors; the jobs' final states; and each server process's RSS at start, peak and end.
With --fail-on-error (CI) it exits 1 on any socket error, any status other than 2xx, any
job not done, or a server that died. Standard library and wrk only.
"""

import argparse
import http.client
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Each wrk thread keeps its status counts; `done` sums them over the threads and prints
# one line the script reads back (wrk's own summary cannot tell 4xx from 5xx).
LUA = r"""
local threads = {}
function setup(thread) table.insert(threads, thread) end
function init(args) s2 = 0; s4 = 0; s5 = 0; other = 0 end
wrk.method = "POST"
wrk.headers["Content-Type"] = "%(ctype)s"
local f = assert(io.open("%(body)s", "rb")); wrk.body = f:read("*a"); f:close()
%(delay)s
function response(status, headers, body)
  if status < 300 then s2 = s2 + 1
  elseif status >= 500 then s5 = s5 + 1
  elseif status >= 400 then s4 = s4 + 1
  else other = other + 1 end
end
function done(summary, latency, requests)
  local a, b, c, d = 0, 0, 0, 0
  for _, t in ipairs(threads) do
    a = a + t:get("s2"); b = b + t:get("s4"); c = c + t:get("s5"); d = d + t:get("other")
  end
  local e = summary.errors
  io.write(string.format("SOAK %%d %%d %%d %%d %%d %%d %%d %%d %%d %%d %%.3f %%.3f %%.3f\n",
    summary.requests, summary.duration, a, b, c, d,
    e.connect, e.read + e.write, e.timeout, e.status,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000, latency.max / 1000))
end
"""


def analytic(duration_s, amplitude=0.2):
    return {"analytic": {"duration_s": duration_s, "sample_rate_hz": 1000,
                         "heave": {"sinusoids": [{"amplitude": amplitude, "omega_rad_s": 1.0}]}}}


def bodies():
    with open(os.path.join(ROOT, "examples/tc1.json")) as f:
        tc1 = json.load(f)
    small = {"platform": "flight-simulator", "options": {"tipover": False}}
    return {
        "kinematics": ("/v1/kinematics/inverse", "application/json", 2, 5, json.dumps(
            {"platform": "flight-simulator", "pose": {"pose": {"heave": 0.1, "roll": 2.0}}})),
        "check-60k": ("/v1/check", "application/json", 2, 0, json.dumps(
            {"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
             "options": {"tipover": False}, "trajectory": tc1})),
        "csv": ("/v1/check?platform=flight-simulator&axes=aerospace", "text/csv", 1, 0,
                open(os.path.join(ROOT, "examples/console/3-hard-landing.csv")).read()),
        "recorded": ("/v1/check", "application/json", 1, 0, json.dumps(
            dict(small, record=True, trajectory=analytic(5)))),
        "jobs": ("/v1/checks", "application/json", 1, 250, json.dumps(
            dict(small, record=True, trajectory=analytic(10)))),
    }


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def start_server(binary, args):
    p = subprocess.Popen([binary, "serve", "--addr", "127.0.0.1:0", *args],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    for line in p.stdout:
        addr = json.loads(line).get("fields", {}).get("addr")
        if addr:
            threading.Thread(target=lambda: [None for _ in p.stdout], daemon=True).start()
            return p, addr
    sys.exit(f"the server exited before listening ({p.wait()})")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_nginx(upstreams, workdir):
    port = free_port()
    servers = "".join(f"    server {a};\n" for a in upstreams)
    user = "user root;" if os.geteuid() == 0 else ""
    conf = f"""{user}
daemon off; worker_processes 1; pid {workdir}/nginx.pid; error_log {workdir}/error.log warn;
events {{ worker_connections 1024; }}
http {{
  access_log off;
  client_body_temp_path {workdir}/body; proxy_temp_path {workdir}/proxy;
  fastcgi_temp_path {workdir}/f; uwsgi_temp_path {workdir}/u; scgi_temp_path {workdir}/s;
  upstream hexguard {{
{servers}    least_conn; keepalive 32;
  }}
  server {{
    listen 127.0.0.1:{port};
    client_max_body_size 80m;
    location / {{
      proxy_pass http://hexguard; proxy_http_version 1.1;
      proxy_set_header Connection ""; proxy_set_header X-Request-Id $request_id;
      proxy_set_header Host $host;
      proxy_read_timeout 120s;
    }}
  }}
}}
"""
    path = os.path.join(workdir, "nginx.conf")
    with open(path, "w") as f:
        f.write(conf)
    nginx = shutil.which("nginx") or "/usr/sbin/nginx"
    p = subprocess.Popen([nginx, "-p", workdir, "-c", path])
    return p, f"127.0.0.1:{port}"


def wait_healthy(addr):
    host, port = addr.rsplit(":", 1)
    for _ in range(100):
        try:
            c = http.client.HTTPConnection(host, int(port), timeout=2)
            c.request("GET", "/healthz")
            if c.getresponse().status == 200:
                return
        except OSError:
            pass
        time.sleep(0.1)
    sys.exit(f"{addr} never became healthy")


def run_wrk(name, addr, route, workdir, duration):
    path, ctype, conns, delay_ms, body = route
    body_path = os.path.join(workdir, f"{name}.body")
    with open(body_path, "w") as f:
        f.write(body)
    delay = f"function delay() return {delay_ms} end" if delay_ms else ""
    lua = os.path.join(workdir, f"{name}.lua")
    with open(lua, "w") as f:
        f.write(LUA % {"ctype": ctype, "body": body_path, "delay": delay})
    cmd = ["wrk", "-t1", f"-c{conns}", f"-d{duration}s", "--timeout", "60s", "-s", lua,
           f"http://{addr}{path}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def parse(out):
    for line in out.splitlines():
        if line.startswith("SOAK "):
            v = line.split()[1:]
            keys = ["requests", "duration_us", "s2xx", "s4xx", "s5xx", "other", "connect",
                    "readwrite", "timeout", "status_errors"]
            r = {k: int(x) for k, x in zip(keys, v[:10])}
            r.update(p50_ms=float(v[10]), p99_ms=float(v[11]), max_ms=float(v[12]))
            return r
    return None


def job_states(addr, workdir):
    """Final states of the jobs submitted (read from their records and the job list)."""
    host, port = addr.rsplit(":", 1)
    c = http.client.HTTPConnection(host, int(port), timeout=10)
    c.request("GET", "/metrics")
    text = c.getresponse().read().decode()
    states = {}
    for line in text.splitlines():
        if line.startswith("hexguard_jobs{"):
            state = line.split('"')[1]
            states[state] = int(float(line.split()[-1]))
    return states


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/hexguard"))
    ap.add_argument("--duration", type=int, default=60)
    ap.add_argument("--replicas", type=int, default=1)
    ap.add_argument("--database", default=None)
    ap.add_argument("--cpu-workers", type=int, default=None)
    ap.add_argument("--fail-on-error", action="store_true")
    ap.add_argument("--routes", default=None,
                    help="a comma-separated subset of the mix, e.g. kinematics,check-60k")
    a = ap.parse_args()
    if a.replicas > 1 and not (a.database or "").startswith("postgres"):
        sys.exit("--replicas > 1 needs --database postgres://... (one registry and queue)")
    workdir = tempfile.mkdtemp(prefix="hexguard-soak-")
    db = a.database or f"sqlite://{workdir}/soak.db"
    extra = ["--database", db, "--max-jobs", "100000", "--timeout-s", "60"]
    if a.cpu_workers:
        extra += ["--cpu-workers", str(a.cpu_workers)]
    servers = [start_server(a.bin, extra) for _ in range(a.replicas)]
    nginx = None
    addr = servers[0][1]
    if a.replicas > 1:
        nginx, addr = start_nginx([s[1] for s in servers], workdir)
    wait_healthy(addr)
    pids = [p.pid for p, _ in servers]
    rss = {pid: [rss_kib(pid), rss_kib(pid), None] for pid in pids}
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            for pid in pids:
                v = rss_kib(pid)
                if v is not None:
                    rss[pid][1] = max(rss[pid][1] or 0, v)
                    rss[pid][2] = v
            time.sleep(0.25)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    routes = bodies()
    if a.routes:
        routes = {n: routes[n] for n in a.routes.split(",")}
    t0 = time.time()
    runs = {n: run_wrk(n, addr, r, workdir, a.duration) for n, r in routes.items()}
    results = {n: parse(p.communicate()[0]) for n, p in runs.items()}
    wall = time.time() - t0
    # Let the queued jobs finish (bounded), then read their states.
    deadline = time.time() + 120
    while time.time() < deadline:
        states = job_states(addr, workdir)
        if states.get("queued", 0) + states.get("running", 0) == 0:
            break
        time.sleep(0.5)
    stop.set()
    sampler.join()
    alive = all(p.poll() is None for p, _ in servers)
    report(a, results, wall, states, rss, alive)
    for p, _ in servers:
        p.terminate()
        p.wait(timeout=60)
    if nginx:
        nginx.terminate()
        nginx.wait()
    shutil.rmtree(workdir, ignore_errors=True)
    bad = not alive or any(
        r is None or r["s4xx"] + r["s5xx"] + r["other"] + r["connect"] + r["readwrite"]
        + r["timeout"] > 0 for r in results.values())
    bad = bad or any(states.get(s, 0) for s in ("failed", "cancelled", "queued", "running"))
    if a.fail_on_error and bad:
        print("FAIL: errors, non-2xx answers, unfinished jobs or a dead server (above)")
        sys.exit(1)


def report(a, results, wall, states, rss, alive):
    print(f"soak: {a.duration} s, {a.replicas} replica(s), {os.cpu_count()} cores, "
          f"wall {wall:.1f} s")
    print(f"{'route':<11} {'requests':>8} {'req/s':>8} {'p50 ms':>8} {'p99 ms':>8} "
          f"{'max ms':>8} {'2xx':>6} {'4xx':>5} {'5xx':>5} {'sock':>5}")
    for n, r in results.items():
        if r is None:
            print(f"{n:<11} wrk gave no result")
            continue
        sock = r["connect"] + r["readwrite"] + r["timeout"]
        rate = r["requests"] / (r["duration_us"] / 1e6)
        print(f"{n:<11} {r['requests']:>8} {rate:>8.1f} {r['p50_ms']:>8.2f} {r['p99_ms']:>8.2f} "
              f"{r['max_ms']:>8.1f} {r['s2xx']:>6} {r['s4xx']:>5} {r['s5xx']:>5} {sock:>5}")
    print("jobs by state:", json.dumps(states, sort_keys=True))
    for pid, (start, peak, end) in rss.items():
        print(f"server {pid}: RSS start {start / 1024:.1f} MiB, peak {peak / 1024:.1f} MiB, "
              f"end {(end or 0) / 1024:.1f} MiB")
    print("servers alive:", alive)


if __name__ == "__main__":
    main()
