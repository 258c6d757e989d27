#!/usr/bin/env python3
"""Write the console exports of examples/console/ the way a motion console writes them:
100 Hz, aerospace axes (x forward, y right, z down; positive pitch nose up), metres and
degrees rounded to 4 decimals. Run from the repository root: python3 examples/console/make.py
"""

import math


def ease(t, length):
    """Quintic soft start: 0 at t = 0, 1 from t = length on, smooth to the second derivative."""
    s = min(max(t / length, 0.0), 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


def write(path, sep, decimal, motion, duration_s=30.0, rate_hz=100):
    header = sep.join(["time_s", "surge_m", "sway_m", "heave_m", "roll_deg", "pitch_deg", "yaw_deg"])
    with open(path, "w") as f:
        f.write(header + "\n")
        for i in range(int(duration_s * rate_hz) + 1):
            t = i / rate_hz
            q = motion(t)
            cells = [f"{t:.2f}"] + [f"{x:.4f}" for x in q]
            f.write(sep.join(c.replace(".", decimal) for c in cells) + "\n")


def takeoff_roll(t):
    """Acceleration cue (surge and nose-up pitch, eased in), with a 12 Hz runway rumble."""
    e = ease(t - 2.0, 6.0)
    rumble = 0.0008 * math.sin(2 * math.pi * 12.0 * t) * ease(t, 1.0)
    return [0.12 * e, 0.0, -0.02 * e + rumble, 0.0, 4.0 * e, 0.0]


def turbulence(t):
    """Light turbulence: a few incommensurate sinusoids on heave, roll and pitch."""
    e = ease(t, 3.0)
    heave = 0.03 * math.sin(1.3 * t) + 0.01 * math.sin(4.1 * t + 1.0)
    roll = 1.5 * math.sin(0.9 * t + 0.3) + 0.4 * math.sin(3.3 * t)
    pitch = 1.0 * math.sin(0.7 * t + 2.0) + 0.3 * math.sin(2.9 * t + 0.5)
    return [0.0, 0.0, e * heave, e * roll, e * pitch, 0.0]


def hard_landing(t):
    """Touchdown: the cabin drops 0.4 m in 0.3 s at t = 10 s (z down is positive heave)."""
    s = min(max((t - 10.0) / 0.3, 0.0), 1.0)
    drop = 0.4 * s * s * s * (10 - 15 * s + 6 * s * s)
    return [0.0, 0.0, -0.2 + drop * ease(t, 1.0), 0.0, 2.0 * ease(t, 3.0), 0.0]


write("examples/console/1-takeoff-roll.csv", ",", ".", takeoff_roll)
write("examples/console/2-turbulence.csv", ";", ",", turbulence)
write("examples/console/3-hard-landing.csv", ",", ".", hard_landing)
