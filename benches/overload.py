#!/usr/bin/env python3
"""Overload scenarios against the release binary, measured from /proc: what the service does
with its threads, memory and cores when callers misbehave. Standard library only.

    cargo build --release && python3 benches/overload.py [target/release/hexguard]

A: six heavy checks (failing, so the advice re-runs each about twenty times) against
   --timeout-s 6 --max-concurrent 4: when the 503s come, and how long the cores stay busy
   after them.
B: sixteen clients each sending a 600 000-sample JSON body at once: peak threads and RSS.
C: an open-file limit of 128 and 200 connections that never finish their headers: whether
   /healthz stays reachable, and how long until the service has recovered.
D: goodput: fifty clients sending 60 001-row JSON checks back to back for 20 s, against
   --timeout-s 30 and against --timeout-s 2: answers by status, and 200s per second. A short
   budget must not lower the 200s a second (work that cannot finish is refused when it
   reaches a worker, not cancelled halfway).

    python3 benches/overload.py target/release/hexguard D    # one scenario
"""

import http.client
import json
import os
import resource
import socket
import subprocess
import sys
import threading
import time

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/hexguard"
TICK = os.sysconf("SC_CLK_TCK")


def start(args, nofile=None):
    def limit():
        if nofile:
            resource.setrlimit(resource.RLIMIT_NOFILE, (nofile, nofile))

    p = subprocess.Popen([BIN, "serve", "--addr", "127.0.0.1:0", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, preexec_fn=limit, text=True)
    for line in p.stdout:
        addr = json.loads(line).get("fields", {}).get("addr")
        if addr:
            threading.Thread(target=lambda: [None for _ in p.stdout], daemon=True).start()
            host, port = addr.rsplit(":", 1)
            return p, (host, int(port))
    raise SystemExit("the server did not start")


def proc(p):
    """(cpu seconds, threads, rss bytes) of the process now."""
    stat = open(f"/proc/{p.pid}/stat").read()
    f = stat[stat.rfind(")") + 2:].split()
    cpu = (int(f[11]) + int(f[12])) / TICK
    status = open(f"/proc/{p.pid}/status").read()
    rss = int(next(l for l in status.splitlines() if l.startswith("VmRSS")).split()[1]) * 1024
    threads = len(os.listdir(f"/proc/{p.pid}/task"))
    return cpu, threads, rss


class Sampler(threading.Thread):
    """Samples the process every 50 ms: peak threads and RSS, and the CPU time series."""

    def __init__(self, p):
        super().__init__(daemon=True)
        self.p, self.stop, self.series = p, False, []

    def run(self):
        while not self.stop:
            try:
                self.series.append((time.monotonic(), *proc(self.p)))
            except (FileNotFoundError, ProcessLookupError, StopIteration):
                return
            time.sleep(0.05)

    def peaks(self):
        return max(s[2] for s in self.series), max(s[3] for s in self.series)

    def busy_until(self):
        """The last moment the process gained CPU time."""
        last = self.series[0][0]
        for a, b in zip(self.series, self.series[1:]):
            if b[1] > a[1]:
                last = b[0]
        return last


def post(addr, path, body, timeout=120):
    c = http.client.HTTPConnection(*addr, timeout=timeout)
    c.request("POST", path, body, {"content-type": "application/json"})
    r = c.getresponse()
    r.read()
    c.close()
    return r.status, time.monotonic()


def parallel(n, fn):
    out = [None] * n
    ts = [threading.Thread(target=lambda i=i: out.__setitem__(i, fn())) for i in range(n)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return out


def scenario_a():
    p, addr = start(["--timeout-s", "6", "--max-concurrent", "4"])
    s = Sampler(p)
    s.start()
    body = json.dumps({"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"},
                       "options": {"advice": True, "tipover": True},
                       "trajectory": {"analytic": {"duration_s": 599, "sample_rate_hz": 1000,
                           "heave": {"sinusoids": [{"amplitude": 0.8, "omega_rad_s": 1.0}]}}}})
    t0 = time.monotonic()
    answers = parallel(6, lambda: post(addr, "/v1/check", body))
    last = max(a[1] for a in answers)
    time.sleep(1.0)
    s.stop = True
    threads, rss = s.peaks()
    print(f"A: statuses {sorted(a[0] for a in answers)}; last answer at {last - t0:.2f} s; "
          f"CPU busy until {max(0.0, s.busy_until() - last) * 1e3:.0f} ms after it (50 ms samples); "
          f"peak threads {threads}, peak RSS {rss / 1e6:.0f} MB")
    p.kill()


def scenario_b():
    p, addr = start([])
    s = Sampler(p)
    s.start()
    rows = [[i / 1000.0, 0.0, 0.0, 0.1 * ((i % 2000) / 2000.0), 0.0, 0.0, 0.0] for i in range(600_000)]
    body = json.dumps({"platform": "hexapod-6x3", "options": {"advice": False},
                       "trajectory": {"rows": rows}}).encode()
    del rows
    t0 = time.monotonic()
    answers = parallel(16, lambda: post(addr, "/v1/check", body))
    total = max(a[1] for a in answers) - t0
    time.sleep(0.5)
    s.stop = True
    threads, rss = s.peaks()
    print(f"B: 16 x {len(body) / 1e6:.1f} MB bodies: statuses {sorted(a[0] for a in answers)} "
          f"in {total:.1f} s; peak threads {threads}, peak RSS {rss / 1e6:.0f} MB; "
          f"RSS after {proc(p)[2] / 1e6:.0f} MB")
    p.kill()


def healthz(addr, timeout=1.0):
    try:
        c = http.client.HTTPConnection(*addr, timeout=timeout)
        c.request("GET", "/healthz")
        ok = c.getresponse().status == 200
        c.close()
        return ok
    except OSError:
        return False


def scenario_c():
    p, addr = start(["--header-timeout-s", "5"], nofile=128)
    socks = []
    for _ in range(200):
        try:
            s = socket.create_connection(addr, timeout=2)
            s.sendall(b"POST /v1/check HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            socks.append(s)
        except OSError:
            pass
    during = healthz(addr)
    t0 = time.monotonic()
    while not healthz(addr) and time.monotonic() - t0 < 30:
        time.sleep(0.1)
    recovered = time.monotonic() - t0
    _, threads, rss = proc(p)
    print(f"C: open-file limit 128, 200 half-sent requests ({len(socks)} connected): /healthz "
          f"{'answered' if during else 'unreachable'} during the flood; answered again after "
          f"{recovered:.1f} s (header timeout 5 s); threads {threads}, RSS {rss / 1e6:.0f} MB; "
          f"process {'alive' if p.poll() is None else 'dead'}")
    for s in socks:
        s.close()
    p.kill()


def scenario_d(duration_s=20.0, clients=50):
    rows = [[i / 1000.0, 0.0, 0.0, 0.05 * ((i % 4000) / 4000.0), 0.0, 0.0, 0.0]
            for i in range(60_001)]
    body = json.dumps({"platform": "hexapod-6x3", "trajectory": {"rows": rows}}).encode()
    del rows
    for timeout in ("30", "2"):
        p, addr = start(["--timeout-s", timeout, "--max-concurrent", str(clients + 8)])
        counts, lock = {}, threading.Lock()
        end = time.monotonic() + duration_s

        def client():
            while time.monotonic() < end:
                try:
                    status, _ = post(addr, "/v1/check", body, timeout=60)
                except OSError:
                    status = "socket error"
                with lock:
                    counts[status] = counts.get(status, 0) + 1

        t0 = time.monotonic()
        parallel(clients, client)
        spent = time.monotonic() - t0
        ok = counts.get(200, 0)
        print(f"D: --timeout-s {timeout}, {clients} clients, {spent:.1f} s: "
              f"{dict(sorted(counts.items(), key=str))}; {ok / spent:.2f} answers 200 a second")
        p.kill()


if __name__ == "__main__":
    chosen = sys.argv[2:] or ["A", "B", "C", "D"]
    for name in chosen:
        {"A": scenario_a, "B": scenario_b, "C": scenario_c, "D": scenario_d}[name]()
