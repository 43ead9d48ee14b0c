#!/usr/bin/env python3
"""Writes the analytic test profiles of the kinematic-oscillation (Klingel) test:

  conical_1_40.prw  -- a wheel of constant conicity lambda = 1/40 with a flange far out;
  crowned_rail.prr  -- a rail head of one crown radius (300 mm) with a gauge corner and face.

Both are chains of straight lines and circular arcs joined with a continuous tangent, sampled
every 0.25 mm of arc length, in SIMPACK profile axes after processing (y lateral, positive away
from the track centre, i.e. the flange / gauge side at negative y; z down, in mm), so the files
need no mirror or inversion. Run from this directory: python3 klingel_profiles.py
"""
import math

STEP = 0.25  # mm of arc length between points


def chain(start, direction_deg, pieces):
    """Points of a tangent-continuous chain in (y, z) starting at `start` heading at
    `direction_deg` (angle of the tangent from +y toward +z). `pieces`: ("line", length) or
    ("arc", radius, turn_deg) with turn > 0 turning from +y toward +z."""
    y, z = start
    a = math.radians(direction_deg)
    pts = [(y, z)]
    for p in pieces:
        if p[0] == "line":
            n = max(1, round(p[1] / STEP))
            for k in range(1, n + 1):
                t = p[1] * k / n
                pts.append((y + t * math.cos(a), z + t * math.sin(a)))
            y, z = pts[-1]
        else:
            r, turn = p[1], math.radians(p[2])
            n = max(1, round(r * abs(turn) / STEP))
            sgn = 1.0 if turn > 0 else -1.0
            # centre on the left (turn > 0) or right of the tangent
            cy, cz = y - sgn * r * math.sin(a), z + sgn * r * math.cos(a)
            for k in range(1, n + 1):
                b = a + turn * k / n
                pts.append((cy + sgn * r * math.sin(b), cz - sgn * r * math.cos(b)))
            a += turn
            y, z = pts[-1]
    return pts


def write(name, kind, comment, header, pts):
    with open(name, "w") as f:
        f.write("! " + "*" * 49 + "\n")
        f.write("! ***        SIMPACK Rail-Wheel Profile         ***\n")
        f.write("! " + "*" * 49 + "\n")
        f.write(f"! File Name      : {name}\n")
        for line in header:
            f.write(f"! {line}\n")
        f.write("  header.begin\n")
        f.write("    version       =  1                       ! Version flag\n")
        f.write(f"    type          =  {kind}                       ! 0=rail profile, 1=wheel profile\n")
        f.write("  header.end\n")
        f.write("  spline.begin\n")
        f.write("    approx.smooth  = +0.000000000000000e+00   ! Approximation smoothing value\n")
        f.write(f"    comment        = '{comment}'\n")
        f.write("    mirror.y       =  0\n")
        f.write("    mirror.z       =  0\n")
        f.write("    inversion      =  0\n")
        f.write("    units.len.f    = +1.000000000000000e+03   ! mm\n")
        f.write("    units.ang.f    = +1.000000000000000e+00   ! rad\n")
        f.write("    point.begin\n")
        for y, z in pts:
            f.write(f"{y:.9E}\t{z:.9E}\n")
        f.write("    point.end\n")
        f.write("  spline.end\n")


LAMBDA = 1.0 / 40.0
cone = math.degrees(math.atan(LAMBDA))

# Wheel, from the field side (y = +60 mm) toward the flange: z = -lambda y on the cone (radius
# r0 - lambda y; the taping line y = 0 at z = 0), then a 20 mm root fillet turning to a 70 deg
# flank, 10 mm of flank, and a 10 mm tip arc over the crest down to -30 deg.
y0 = 60.0
cone_len = (y0 + 30.0) * math.sqrt(1.0 + LAMBDA**2)  # cone down to y = -30 mm
wheel = chain(
    (y0, -LAMBDA * y0),
    180.0 - cone,  # heading toward -y, z increasing at slope lambda
    [("line", cone_len), ("arc", 20.0, -(70.0 - cone)), ("line", 10.0), ("arc", 10.0, 100.0)],
)
# heading 180 - cone: toward -y with dz/d(-y) = +lambda; the fillet turns the heading down to
# 110 deg (a 70 deg flank, z growing), the tip arc on to 210 deg (down the back at 30 deg)
assert abs(wheel[0][1] + LAMBDA * y0) < 1e-12
write(
    "conical_1_40.prw",
    1,
    "conical test wheel, lambda = 1/40, flange root at 30 mm [stand-in, analytic]",
    [
        "Analytic test wheel for the kinematic-oscillation (Klingel) test, written by",
        "klingel_profiles.py (same directory). Tread: a straight cone z = -y/40 (mm, z down =",
        "larger radius) from y = +60 (field side) to y = -30 mm (toward the flange), so the",
        "rolling radius is r0 - y/40 with r0 at y = 0 (the taping line). Flange (never touched",
        "within +-3 mm of lateral shift): 20 mm root fillet to a 70 deg flank, 10 mm of flank,",
        "10 mm tip arc over the crest (ends 66.1 mm inside the taping line). Lines and arcs joined",
        "tangentially, sampled every 0.25 mm of arc length.",
    ],
    wheel,
)

# Rail, from the gauge face (bottom, y < 0) over the head to the field side: a gauge face from
# 30 mm below the top, a 12 mm gauge-corner arc, then the 300 mm crown (top at y = 0, z = 0)
# to y = +36 mm.
R = 300.0
rc = 12.0
th_gauge = math.asin(25.0 / R)  # crown spans y = -25 ... +36 mm
th_field = math.asin(36.0 / R)
# crown point at normal angle th (toward -y): (-R sin th, R (1 - cos th)); corner centre on that
# normal, rc from the surface
py, pz = -R * math.sin(th_gauge), R * (1 - math.cos(th_gauge))
cy, cz = py + rc * math.sin(th_gauge), pz + rc * math.cos(th_gauge)
# the face leans 5 deg off vertical: the reader needs a strictly monotonic lateral coordinate
th_face = math.radians(85.0)
fy, fz = cy - rc * math.sin(th_face), cz - rc * math.cos(th_face)
face_len = (30.0 - fz) / math.sin(th_face)
n = round(face_len / STEP)
rail = []
for k in range(n, 0, -1):
    t = face_len * k / n
    rail.append((fy - t * math.cos(th_face), fz + t * math.sin(th_face)))
n = round(rc * (th_face - th_gauge) / STEP)
for k in range(0, n + 1):
    th = th_face - (th_face - th_gauge) * k / n
    rail.append((cy - rc * math.sin(th), cz - rc * math.cos(th)))
n = round(R * (th_gauge + th_field) / STEP)
for k in range(1, n + 1):
    th = th_gauge - (th_gauge + th_field) * k / n
    rail.append((-R * math.sin(th), R * (1 - math.cos(th))))
face_y = rail[0][0]
write(
    "crowned_rail.prr",
    0,
    "crowned test rail, crown radius 300 mm [stand-in, analytic]",
    [
        "Analytic test rail for the kinematic-oscillation (Klingel) test, written by",
        "klingel_profiles.py (same directory). Head: one crown circle of radius 300 mm, top at",
        "y = 0, z = 0 (z down), from y = -25 mm (gauge side) to y = +36 mm (field side); a 12 mm",
        "gauge-corner arc tangent to it, turning to a gauge face 5 deg off vertical (the reader",
        f"needs a monotonic y) that ends 30 mm below the top at y = {face_y:.4f} mm. No",
        "inclination (the test track sets rail_inclination = 0). Lines and arcs joined",
        "tangentially, sampled every 0.25 mm of arc length.",
    ],
    rail,
)
print("wheel", wheel[0], wheel[-1], "rail face", face_y)
