#!/usr/bin/env python3
"""Writes the two scenes BENCHMARKS.md uses to show where grids and octrees win and lose.

  benches/accel_scenes.py OUT_DIR [BUNNY.obj]

- soup.obj: 100,000 small triangles (edge about 0.01) uniform in the unit cube, from a fixed
  seed: the uniform case a grid is made for.
- bunny-stadium.obj: the bunny (default ../shared/data/meshes/stanford-bunny.obj) inside a
  closed box 100 times its size (12 large triangles): the "teapot in a stadium" case, where a
  uniform grid puts the whole bunny into a few cells.
Pure Python (no numpy), deterministic.
"""
import os
import random
import sys


def soup(path, n=100_000, size=0.01, seed=7):
    rng = random.Random(seed)
    with open(path, "w") as f:
        for _ in range(n):
            c = [rng.random() for _ in range(3)]
            for _ in range(3):
                f.write("v %.7f %.7f %.7f\n" % tuple(c[k] + (rng.random() - 0.5) * size for k in range(3)))
        for i in range(n):
            f.write("f %d %d %d\n" % (3 * i + 1, 3 * i + 2, 3 * i + 3))


def stadium(path, bunny):
    vs, fs = [], []
    with open(bunny) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                vs.append(tuple(float(x) for x in w[1:4]))
            elif w[0] == "f":
                fs.append([int(x.split("/")[0]) for x in w[1:]])
    lo = [min(v[k] for v in vs) for k in range(3)]
    hi = [max(v[k] for v in vs) for k in range(3)]
    c = [(lo[k] + hi[k]) / 2 for k in range(3)]
    r = 50 * max(hi[k] - lo[k] for k in range(3))
    base = len(vs)
    box = [(c[0] + (r if i & 1 else -r), c[1] + (r if i & 2 else -r), c[2] + (r if i & 4 else -r)) for i in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    with open(path, "w") as f:
        for v in vs + box:
            f.write("v %r %r %r\n" % v)
        for face in fs:
            f.write("f " + " ".join(str(i) for i in face) + "\n")
        for q in quads:
            a, b, cc, d = (base + i + 1 for i in q)
            f.write("f %d %d %d\nf %d %d %d\n" % (a, b, cc, a, cc, d))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    bunny = sys.argv[2] if len(sys.argv) > 2 else "../shared/data/meshes/stanford-bunny.obj"
    os.makedirs(out, exist_ok=True)
    soup(os.path.join(out, "soup.obj"))
    stadium(os.path.join(out, "bunny-stadium.obj"), bunny)
