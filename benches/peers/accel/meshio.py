"""Minimal OBJ and ray-file readers shared by the accel peer scripts.

Only what the accelerator benchmark needs: vertex positions (`v`) and faces (`f`).
Everything else (vt, vn, groups, materials, ...) is skipped.
"""

import sys

import numpy as np


def load_obj(path):
    """Read an OBJ file's positions and faces; return (vertices Vx3 float32, triangles Tx3 int64).

    Face corners may be written `v`, `v/vt`, `v//vn` or `v/vt/vn`; indices are 1-based, and a
    negative index counts back from the last vertex read so far (-1 is the latest). A polygon
    with n corners becomes n-2 triangles (v0, vi, vi+1) for i = 1..n-2, in file order, which is
    how luxel fan-triangulates convex faces: for a pure triangle mesh, triangle index = face
    index. (A non-convex polygon may be split differently by luxel, so its triangle ids would
    not match; the benchmark meshes are pure triangle meshes.) A line ending in a backslash continues on the next line.
    """
    positions = []
    tris = []
    nverts = 0
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        pending = ""
        for lineno, raw in enumerate(f, 1):
            line = raw.rstrip("\r\n")
            if line.endswith("\\"):
                pending += line[:-1] + " "
                continue
            if pending:
                line = pending + line
                pending = ""
            hash_at = line.find("#")
            if hash_at >= 0:
                line = line[:hash_at]
            parts = line.split()
            if not parts:
                continue
            tag = parts[0]
            if tag == "v":
                if len(parts) < 4:
                    raise ValueError(f"{path}:{lineno}: a vertex needs x y z")
                positions.append((float(parts[1]), float(parts[2]), float(parts[3])))
                nverts += 1
            elif tag == "f":
                corners = []
                for tok in parts[1:]:
                    i = int(tok.split("/", 1)[0])
                    if i > 0:
                        i -= 1
                    elif i < 0:
                        i += nverts
                    else:
                        raise ValueError(f"{path}:{lineno}: vertex index 0")
                    if not 0 <= i < nverts:
                        raise ValueError(f"{path}:{lineno}: vertex index {tok} out of range")
                    corners.append(i)
                if len(corners) < 3:
                    raise ValueError(f"{path}:{lineno}: a face needs at least 3 corners")
                v0 = corners[0]
                for k in range(1, len(corners) - 1):
                    tris.append((v0, corners[k], corners[k + 1]))
    # Positions are parsed as float64 and rounded once to float32, as a float32 reader would.
    vertices = np.asarray(positions, dtype=np.float64).reshape(-1, 3).astype(np.float32)
    triangles = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    return vertices, triangles


def load_rays(path):
    """Read an N x 6 or N x 8 ray array (ox oy oz dx dy dz [t_min t_max]) from a .npy file.

    Returns an N x 8 float32 array; N x 6 input gets t_min = 0 and t_max = inf.
    """
    rays = np.load(path, allow_pickle=False)
    if rays.ndim != 2 or rays.shape[1] not in (6, 8):
        raise ValueError(f"{path}: expected an N x 6 or N x 8 array, got shape {rays.shape}")
    if rays.dtype != np.float32:
        print(f"warning: {path} is {rays.dtype}, not float32: rounding to float32", file=sys.stderr)
        rays = rays.astype(np.float32)
    if rays.shape[1] == 6:
        out = np.empty((rays.shape[0], 8), dtype=np.float32)
        out[:, :6] = rays
        out[:, 6] = 0.0
        out[:, 7] = np.inf
        rays = out
    return np.ascontiguousarray(rays)
