#!/usr/bin/env python3
"""Writes knot.obj: a tube around a trefoil knot, with smooth vertex normals.

Run from this folder: python3 make_knot.py  (no dependencies beyond the standard library).
The tube follows p(t) = (sin t + 2 sin 2t, cos t - 2 cos 2t, -sin 3t) / 3 with a rotation-
minimizing frame (parallel transport), so the quads are not twisted.
"""
import math

N, M, R = 240, 20, 0.12  # segments along the knot, around the tube, tube radius


def curve(t):
    return ((math.sin(t) + 2 * math.sin(2 * t)) / 3,
            (math.cos(t) - 2 * math.cos(2 * t)) / 3,
            -math.sin(3 * t) / 3)


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def norm(a):
    l = math.sqrt(sum(x * x for x in a))
    return tuple(x / l for x in a)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


pts = [curve(2 * math.pi * i / N) for i in range(N)]
tangents = [norm(sub(pts[(i + 1) % N], pts[i - 1])) for i in range(N)]
# Parallel transport of a normal along the closed curve, then spread the closing twist.
n = norm(cross(tangents[0], (0.0, 0.0, 1.0)))
frames = []
for i in range(N):
    t = tangents[i]
    n = norm(sub(n, tuple(dot(n, t) * x for x in t)))
    frames.append((n, cross(t, n)))
end = frames[-1][0]
t0 = tangents[0]
n0, b0 = frames[0]
twist = math.atan2(dot(end, b0), dot(end, n0))
lines = ["# trefoil knot tube, written by make_knot.py"]
normals = []
for i in range(N):
    n, b = frames[i]
    for j in range(M):
        a = 2 * math.pi * j / M - twist * i / N
        d = tuple(math.cos(a) * x + math.sin(a) * y for x, y in zip(n, b))
        p = tuple(c + R * x for c, x in zip(pts[i], d))
        lines.append("v %.6f %.6f %.6f" % p)
        normals.append("vn %.6f %.6f %.6f" % d)
lines += normals
for i in range(N):
    for j in range(M):
        a = i * M + j + 1
        b = ((i + 1) % N) * M + j + 1
        c = ((i + 1) % N) * M + (j + 1) % M + 1
        d = i * M + (j + 1) % M + 1
        # Counter-clockwise seen from outside.
        lines.append("f %d//%d %d//%d %d//%d" % (a, a, c, c, b, b))
        lines.append("f %d//%d %d//%d %d//%d" % (a, a, d, d, c, c))
open("knot.obj", "w").write("\n".join(lines) + "\n")
