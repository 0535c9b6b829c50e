#!/usr/bin/env python3
"""Make a ray file (N x 8 float32 .npy) without luxel, for testing the peer scripts.

run.sh does not use this: there luxel writes the rays it casts (`--write-rays`), and the peers
cast those. This is for checking peers.py and compare.py on their own.

  make_rays.py MESH.obj OUT.npy --kind camera [--camera-json FILE] [--rays N] [--seed S]
  make_rays.py MESH.obj OUT.npy --kind random [--rays N] [--seed S]

camera: a pinhole camera, one jittered ray per pixel of a square image of about N pixels
  (sqrt(N) x sqrt(N)), as in shared/data/ref/rays_stanford-bunny_camera.json: pixel sample
  px = (col + U)/W, py = (row + U)/H with numpy default_rng(seed), row-major, first all px then
  all py draws; d = normalize(fwd + (2px-1) tan(fov/2) right + (1-2py) tan(fov/2) up). With
  --camera-json the eye, look_at, up, fov, width and height come from that file (and the seed
  defaults to 7, which reproduces the reference rays exactly); otherwise the camera looks down
  -z at the bounding-box centre from centre + (0, 0, 2.3 * half diagonal), fov 40 degrees.
random: origins uniform in the mesh's bounding box, directions uniform on the sphere.
Every ray has t_min = 0 and t_max = inf.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from meshio import load_obj  # noqa: E402


def camera_rays(eye, look_at, up, fov_y_deg, width, height, seed):
    eye = np.asarray(eye, dtype=np.float64)
    fwd = np.asarray(look_at, dtype=np.float64) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.asarray(up, dtype=np.float64))
    right /= np.linalg.norm(right)
    up2 = np.cross(right, fwd)
    n = width * height
    rng = np.random.default_rng(seed)
    ux = rng.random(n)
    uy = rng.random(n)
    idx = np.arange(n)
    px = (idx % width + ux) / width
    py = (idx // width + uy) / height
    t = math.tan(math.radians(fov_y_deg) / 2)
    d = fwd + ((2 * px - 1) * t)[:, None] * right + ((1 - 2 * py) * t)[:, None] * up2
    d /= np.linalg.norm(d, axis=1)[:, None]
    rays = np.empty((n, 8), dtype=np.float32)
    rays[:, 0:3] = eye.astype(np.float32)
    rays[:, 3:6] = d.astype(np.float32)
    rays[:, 6] = 0.0
    rays[:, 7] = np.inf
    return rays


def random_rays(lo, hi, n, seed):
    rng = np.random.default_rng(seed)
    o = lo + rng.random((n, 3)) * (hi - lo)
    d = rng.standard_normal((n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    rays = np.empty((n, 8), dtype=np.float32)
    rays[:, 0:3] = o.astype(np.float32)
    rays[:, 3:6] = d.astype(np.float32)
    rays[:, 6] = 0.0
    rays[:, 7] = np.inf
    return rays


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh")
    ap.add_argument("out")
    ap.add_argument("--kind", choices=["camera", "random"], required=True)
    ap.add_argument("--rays", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--camera-json")
    args = ap.parse_args()

    vertices, triangles = load_obj(args.mesh)
    used = vertices[np.unique(triangles)].astype(np.float64)
    lo, hi = used.min(axis=0), used.max(axis=0)
    if args.kind == "camera":
        if args.camera_json:
            with open(args.camera_json) as f:
                cam = json.load(f)
            seed = 7 if args.seed is None else args.seed
            rays = camera_rays(cam["eye"], cam["look_at"], cam["up"], cam["fov_y_deg"],
                               cam["width"], cam["height"], seed)
        else:
            side = max(1, int(round(math.sqrt(args.rays))))
            centre = (lo + hi) / 2
            dist = 2.3 * np.linalg.norm(hi - lo) / 2
            seed = 7 if args.seed is None else args.seed
            rays = camera_rays(centre + [0, 0, dist], centre, [0, 1, 0], 40.0, side, side, seed)
    else:
        seed = 11 if args.seed is None else args.seed
        rays = random_rays(lo, hi, args.rays, seed)
    np.save(args.out, rays)
    print(f"{args.out}: {rays.shape[0]} {args.kind} rays", file=sys.stderr)


if __name__ == "__main__":
    main()
