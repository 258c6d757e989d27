"""Schemathesis hooks for hexguard's conformance run (.ci/schemathesis).

Random bodies that merely fit the schema almost never name a preset or describe a reachable
motion, so every POST would stop at a 404 or 422. These hooks keep the fuzzed structure but
put sane values where the physics needs them (a preset, a short analytic trajectory, the
neutral leg lengths), so the POST endpoints also reach their 200 answers; and they count the
statuses per operation so the run can prove it (HEXGUARD_ST_STATS names the file).
"""

import atexit
import hashlib
import json
import os
from collections import defaultdict

import requests
import schemathesis

BASE = os.environ.get("HEXGUARD_URL", "http://127.0.0.1:18080")
PLATFORMS = ["hexapod-6x3", "flight-simulator", "wood-pneumatic-0.4", "hydraulic-natural-frequency"]
PAYLOADS = {"hexapod-6x3": "6x3-top-assembly", "flight-simulator": "flight-simulator-cabin",
            "wood-pneumatic-0.4": "wood-plate-50kg", "hydraulic-natural-frequency": None}
STATS = defaultdict(lambda: defaultdict(int))


def neutral_lengths(platform):
    """The leg lengths at the neutral pose, from the service itself."""
    r = requests.post(f"{BASE}/v1/kinematics/inverse", json={"platform": platform, "pose": {}}, timeout=10)
    r.raise_for_status()
    return [leg["length_m"] for leg in r.json()["results"][0]["legs"]]


LENGTHS = {p: neutral_lengths(p) for p in PLATFORMS}


def small(x, limit):
    """A generated number folded into [-limit, limit] (keeps its sign and digits)."""
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return 0.0
    x = float(x)
    while abs(x) > limit:
        x /= 10.0
    return x


def trajectory(t):
    """The fuzzed trajectory, made short and analytic unless it already is short rows."""
    a = t.get("analytic") if isinstance(t, dict) else None
    if not isinstance(a, dict):
        a = {}
    motion = {}
    for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw"):
        d = a.get(dof)
        if isinstance(d, dict):
            waves = d.get("sinusoids") if isinstance(d.get("sinusoids"), list) else []
            motion[dof] = {
                "offset": small(d.get("offset", 0.0), 0.05),
                "sinusoids": [
                    {"amplitude": small(w.get("amplitude", 0.0) if isinstance(w, dict) else 0.0, 0.1),
                     "frequency_hz": abs(small(w.get("frequency_hz", 0.5) if isinstance(w, dict) else 0.5, 2.0))}
                    for w in waves[:3]
                ],
            }
    return {"angle_unit": "deg", "analytic": {"duration_s": 1.0, "sample_rate_hz": 100.0, **motion}}


def pick(body, n):
    """A choice among n made from the body itself (hooks must not draw random numbers)."""
    digest = hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).digest()
    return digest[0] % n


def dynamics(d, platform, choice):
    d = d if isinstance(d, dict) else {}
    out = {}
    if PAYLOADS[platform] and choice % 10 < 7:
        out["payload"] = PAYLOADS[platform]
    elif isinstance(d.get("payload"), dict):
        out["payload"] = {"mass_kg": abs(small(d["payload"].get("mass_kg", 100.0), 1000.0))}
    if "gravity_m_s2" in d:
        out["gravity_m_s2"] = abs(small(d["gravity_m_s2"], 20.0))
    return out


def pose(p):
    p = p if isinstance(p, dict) else {}
    q = p.get("pose") if isinstance(p.get("pose"), dict) else {}
    out = {"pose": {k: small(v, 0.02) for k, v in q.items() if k in ("surge", "sway", "heave", "roll", "pitch", "yaw")}}
    for part in ("velocity", "acceleration"):
        if isinstance(p.get(part), dict):
            out[part] = {k: small(v, 0.1) for k, v in p[part].items()
                         if k in ("surge", "sway", "heave", "roll", "pitch", "yaw")}
    return out


@schemathesis.hook
def map_body(ctx, body):
    if not isinstance(body, dict):
        return body
    path = ctx.operation.path
    choice = pick(body, 240)
    platform = PLATFORMS[choice % len(PLATFORMS)]
    body["platform"] = platform
    if path in ("/v1/check", "/v1/checks"):
        body["trajectory"] = trajectory(body.get("trajectory"))
        body["dynamics"] = dynamics(body.get("dynamics"), platform, choice)
        body["options"] = {"advice": choice % 5 == 0, "tipover": False, "max_violations": 50}
    elif path == "/v1/screenings":
        # A few short checks, each on a preset: the 202 of a screening with its rows.
        body.pop("platform", None)
        checks = body.get("checks") if isinstance(body.get("checks"), list) else []
        body["checks"] = [
            {"platform": PLATFORMS[(choice + i) % len(PLATFORMS)],
             "trajectory": trajectory(c.get("trajectory") if isinstance(c, dict) else None),
             "options": {"advice": False, "tipover": False}}
            for i, c in enumerate(checks[:3] or [{}])
        ]
    elif path == "/v1/screenings/{id}/rerun":
        # Every file on one preset, or each on its own (an empty change).
        body.clear()
        if choice % 3:
            body["platform"] = platform
    elif path == "/v1/kinematics/inverse":
        body.pop("poses", None)
        body["pose"] = pose(body.get("pose"))
        body.pop("absolute", None)
    elif path == "/v1/kinematics/forward":
        body.pop("batch", None)
        body.pop("start", None)
        body.pop("absolute", None)
        body["lengths_m"] = LENGTHS[platform]
    elif path in ("/v1/dynamics/inverse", "/v1/feasibility"):
        body.pop("states", None)
        body.pop("absolute", None)
        body["state"] = pose(body.get("state"))
        body["dynamics"] = dynamics(body.get("dynamics"), platform, choice)
        masses = body.get("precharge_masses_kg")
        if isinstance(masses, list):
            body["precharge_masses_kg"] = [abs(small(m, 1e5)) for m in masses[:5]]
    elif path == "/v1/envelope":
        # The datasheet of a preset: a short chart and coarse polygons keep each call brief.
        body["dynamics"] = dynamics(body.get("dynamics"), platform, choice)
        env = body.get("envelope") if isinstance(body.get("envelope"), dict) else {}
        freqs = env.get("frequencies_hz") if isinstance(env.get("frequencies_hz"), list) else []
        body["envelope"] = {"frequencies_hz": sorted({abs(small(f, 5.0)) or 1.0 for f in freqs[:2]}),
                            "directions": 8}
        if platform == "hydraulic-natural-frequency":
            body["envelope"]["pairs"] = [["surge", "pitch"]]
    elif path == "/v1/frequencies":
        body["platform"] = "hydraulic-natural-frequency" if choice % 2 else "hexapod-6x3"
        body["dynamics"] = dynamics(body.get("dynamics"), body["platform"], choice)
        body.pop("poses", None)
        body.pop("absolute", None)
        body["pose"] = pose(body.get("pose"))
    elif path == "/v1/workspace/scan":
        body["dynamics"] = dynamics(body.get("dynamics"), platform, choice)
        scan = body.get("scan") if isinstance(body.get("scan"), dict) else {}
        body["scan"] = {"points_per_dof": 3, "refine": bool(scan.get("refine", False))}
    elif path == "/v1/tipover":
        body["platform"] = "flight-simulator"
        body["dynamics"] = {"payload": "flight-simulator-cabin"}
        body["tipover"] = {"directions": 4, "max_tilt_deg": 30}
    return body


SCREENING = []


def a_screening():
    """The id of one small screening, made once, for the calls that need one."""
    if not SCREENING:
        checks = [{"platform": p, "trajectory": trajectory(None),
                   "options": {"advice": False, "tipover": False}} for p in PLATFORMS[:2]]
        r = requests.post(f"{BASE}/v1/screenings", json={"checks": checks}, timeout=30)
        r.raise_for_status()
        SCREENING.append(r.json()["id"])
    return SCREENING[0]


@schemathesis.hook
def map_path_parameters(ctx, path_parameters):
    # Mostly a screening that exists, so a rerun reaches its 202; else the fuzzed id (404).
    if path_parameters and ctx.operation.path.startswith("/v1/screenings/{id}") and pick(path_parameters, 4):
        path_parameters["id"] = a_screening()
    return path_parameters


@schemathesis.hook
def after_call(ctx, case, response):
    STATS[f"{case.method} {case.path}"][str(response.status_code)] += 1


@atexit.register
def write_stats():
    out = os.environ.get("HEXGUARD_ST_STATS")
    if out:
        with open(out, "w") as f:
            json.dump(STATS, f, indent=1, sort_keys=True)



@schemathesis.check
def readiness_says_why(ctx, response, case):
    """A 503 from /readyz is a readiness probe's answer, not a server error, only when saturated.

    The run allows /readyz a 503 (schemathesis.toml beside this file): a replica whose CPU
    workers are all busy with a request waiting is taken out of the balancer by design, and
    the fuzzing's own checks keep the two workers busy. This check holds each such 503 to its
    body: saturated, with every worker busy and someone waiting. The run has no other reason
    to be unready (an in-memory database, no shutdown), so any other 503 fails it.
    """
    if case.path != "/readyz" or response.status_code != 503:
        return None
    body = response.json()
    assert body.get("status") == "saturated", f"/readyz answered 503 and not for saturation: {body}"
    assert body["cpu_busy"] >= body["cpu_workers"] and body["waiting"] > 0, f"saturated without the load: {body}"
    return None
