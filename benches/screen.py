#!/usr/bin/env python3
"""`hexguard screen` against the sum of its files' single checks, whole processes. Standard
library only.

    cargo build --release && python3 benches/screen.py [target/release/hexguard] [--runs 5]

Writes a library of 200 console exports (10 s at 100 Hz, heave eased in, quantised to
0.1 mm with noise; two fail, one is no export) into a scratch folder, then times, as medians
of --runs runs (each after a warm-up):
  single: `hexguard check` once per file, one after the other (the sum of the single-file
          check times, as a script without `screen` spends them);
  jobs=1: `hexguard screen DIR --jobs 1`;
  jobs=N: `hexguard screen DIR --jobs N` for N = 2 .. the cores.
and prints each with its ratio to `single` and to `jobs=1`.
"""

import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

PLATFORM = "hexapod-6x3"


def library(folder):
    paths = []
    for i in range(200):
        sub = os.path.join(folder, f"aircraft-{i % 4}")
        os.makedirs(sub, exist_ok=True)
        path = os.path.join(sub, f"run-{i:03}.csv")
        paths.append(path)
        if i == 77:
            open(path, "wb").write(b"\x89PNG\r\n\x1a\n\x00\x00binary")
            continue
        amplitude = 1.5 if i in (13, 152) else 0.05 + 0.001 * (i % 50)
        f_hz = 0.2 + 0.01 * (i % 30)
        with open(path, "w") as out:
            out.write("t,surge,sway,heave,roll,pitch,yaw\n")
            for k in range(1001):
                t = k * 0.01
                e = min(t / 2, 1)
                ease = e**3 * (10 - 15 * e + 6 * e * e)
                noise = 2e-5 * (((k * 7919 + i * 104729) % 11) - 5) / 5
                z = amplitude * ease * math.sin(2 * math.pi * f_hz * t) + noise
                out.write(f"{t:.2f},0,0,{round(z * 1e4) / 1e4:.4f},0,0,0\n")
    return sorted(paths)


def timed(run, runs):
    run()
    spent = []
    for _ in range(runs):
        start = time.perf_counter()
        run()
        spent.append(time.perf_counter() - start)
    return statistics.median(spent)


def main():
    args = [a for a in sys.argv[1:]]
    runs = 5
    if "--runs" in args:
        i = args.index("--runs")
        runs = int(args[i + 1])
        del args[i : i + 2]
    binary = args[0] if args else "target/release/hexguard"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    with tempfile.TemporaryDirectory() as folder:
        paths = library(folder)

        def single():
            for p in paths:
                subprocess.run([binary, "check", "--platform", PLATFORM, "--trajectory", p], **quiet)

        def screen(jobs):
            return lambda: subprocess.run(
                [binary, "screen", folder, "--platform", PLATFORM, "--jobs", str(jobs)], **quiet
            )

        base = timed(single, runs)
        print(f"single checks, one after the other: {base:.3f} s")
        one = timed(screen(1), runs)
        print(f"screen --jobs 1: {one:.3f} s ({one / base:.2f}x the single checks)")
        for jobs in range(2, (os.cpu_count() or 1) + 1):
            t = timed(screen(jobs), runs)
            print(f"screen --jobs {jobs}: {t:.3f} s ({t / base:.2f}x the single checks, "
                  f"{t / one:.2f}x --jobs 1)")


if __name__ == "__main__":
    main()
