"""Writes two-dof-circle.json: the two-DOF paper's reference motion, platform tilt
theta = 10 deg with the tilt direction phi running from pi to 3 pi at pi rad/s (2 s).

The platform normal z'' = Ry(beta) Rx(alpha) e_z = (cos a sin b, -sin a, cos a cos b) must
make the angle theta with z, its projection on xy the angle phi with -y (turning towards +x):
sin a = sin theta cos phi, cos a sin b = sin theta sin phi. Rows are
[t, surge, sway, heave, roll, pitch, yaw, 6 rates, 6 accelerations] in s, m, deg; the rates
and accelerations come from central differences of the exact angles with a 1e-4 s step.
"""
import json, math

THETA = math.radians(10.0)
RATE_HZ = 500

def angles(t):
    phi = math.pi + math.pi * t
    a = math.asin(math.sin(THETA) * math.cos(phi))
    b = math.asin(math.sin(THETA) * math.sin(phi) / math.cos(a))
    return math.degrees(a), math.degrees(b)

h = 1e-4
rows = []
for i in range(2 * RATE_HZ + 1):
    t = i / RATE_HZ
    (a, b), (ap, bp), (am, bm) = angles(t), angles(t + h), angles(t - h)
    rate = ((ap - am) / (2 * h), (bp - bm) / (2 * h))
    acc = ((ap - 2 * a + am) / h**2, (bp - 2 * b + bm) / h**2)
    rows.append([t, 0, 0, 0, a, b, 0, 0, 0, 0, rate[0], rate[1], 0, 0, 0, 0, acc[0], acc[1], 0])
rows = [[round(x, 9) for x in r] for r in rows]
json.dump({"continues_motion": True, "rows": rows}, open("two-dof-circle.json", "w"), separators=(",", ":"))
