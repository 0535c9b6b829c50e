#!/usr/bin/env python3
"""Time other libraries' mesh subdivision and simplification on the shared test meshes.

  peers.py [--json] [--repeat N] [--tasks loop,catmull-clark,simplify] [--tools a,b,...]
           [--meshes-dir DIR] [--samples N] [--no-distances] [--keep DIR]

Measurements (tool ids for --tools in brackets):

  loop           Loop subdivision, 3 levels, stanford-bunny.obj (69,451 triangles -> 4,444,864):
                 [libigl] igl.loop(V, F, number_of_subdivs=3) (the reference surface, see below);
                 [open3d] TriangleMesh.subdivide_loop(number_of_iterations=3);
                 [pymeshlab] meshing_surface_subdivision_loop(loopweight='Loop', iterations=3,
                 threshold=PercentageValue(0)): threshold 0 so that every edge is split (the
                 filter's other weights are 'Enhance regularity' and 'Enhance continuity'; there
                 is no 'Warren');
                 [trimesh] trimesh.remesh.subdivide_loop(V, F, iterations=3), numpy code, on the
                 mesh with its unreferenced vertices removed first, untimed (it fails on a
                 vertex with no neighbours: the bunny has 1,113);
                 [luxel] luxel mesh subdivide IN OUT.ply --scheme loop --levels 3 (see luxel
                 below).
  catmull-clark  Catmull-Clark, 3 levels, spot-quadrangulated.obj (2,928 quads -> 187,392):
                 [pyopensubdiv-c] OpenSubdiv 3.4.4 Far::TopologyRefiner, uniform refinement, via
                 the C functions of pyOpenSubdiv's library called with numpy buffers (refine and
                 copy out vertices and quads; the reference surface);
                 [pyopensubdiv] the same through its Python API pyOpenSubdiv.pysubdivision.
                 pysubdivide (Python lists in and out: what a user of the package gets);
                 [pymeshlab] meshing_surface_subdivision_catmull_clark(iterations=3) on a
                 pymeshlab.Mesh made from the quads (a polygon mesh: triangles with faux edges).
                 The wheel's OpenSubdiv is a -O0 build (its trivial inline methods are emitted
                 as unoptimized out-of-line code), so its times are no measure of OpenSubdiv.
                 No other PyPI package does Catmull-Clark usably here: bpy (Blender, OpenSubdiv
                 inside) needs numpy < 2, which the shared venv cannot have.
                 [luxel] luxel mesh subdivide IN OUT.ply --scheme catmull-clark --levels 3
                 (it carries the file's texture coordinates along, face-varying, which the
                 other tools are not given; the PLY it writes has u, v and its vertices split
                 where the UVs have seams).
  simplify       stanford-bunny.obj and ogre.obj to 10 % and 1 % of their triangles
                 (target = round(fraction x input)):
                 [meshoptimizer] meshopt_simplify through meshoptimizer's Python binding,
                 target_index_count = 3 x target, target_error = 1.0 (relative to the mesh
                 extent: no error limit, the count is the stop), options 0; the achieved count
                 and meshopt's result_error are recorded;
                 [fast-simplification] fast_simplification.simplify(V, F, target_count=target)
                 (agg 7, the default);
                 [libigl-qslim] igl.qslim(V, F, max_m=target);
                 [libigl-decimate] igl.decimate(V, F, max_m=target) (shortest edge first,
                 midpoint placement: not a quadric method); both return an empty mesh for input
                 they reject (ogre.obj: 3 non-manifold vertices), reported as a failure;
                 [pymeshlab] meshing_decimation_quadric_edge_collapse(targetfacenum=target), the
                 other parameters at their defaults (qualitythr 0.3, optimalplacement,
                 autoclean, boundary not preserved);
                 [open3d] TriangleMesh.simplify_quadric_decimation(
                 target_number_of_triangles=target);
                 [luxel] luxel mesh simplify IN OUT.ply --faces target (its other options at
                 their defaults); its faces_after, error_max and error_max_relative are
                 recorded.
  luxel          The luxel binary is $LUXEL, else target/release/luxel under the repository root
                 (run.sh builds that with cargo build --release when it is missing and luxel is
                 among the tools). Each run is the whole command on the OBJ file, with --json -q;
                 the timed value is the "seconds" of its JSON line, which luxel measures around
                 the operation alone (no reading or writing files), like the peers' times;
                 seconds_wall_median / seconds_wall_all are the wall time of the whole command
                 (process start, reading the OBJ, writing the binary PLY) for comparison, and
                 cpu_per_wall is over the whole command too (luxel may use several threads).
                 The PLY it writes is read back with a small numpy reader for the distances.

Input: positions parsed as float64 and rounded to float32 (as accel/meshio.py and luxel read
them), passed to each tool as the dtype and layout it takes, prepared before the clock starts;
polygons are fan-split (v0, vi, vi+1) in file order where triangles are needed. Each tool gets
the mesh as read, unreferenced vertices included (except trimesh, see above); luxel reads the
OBJ file itself.

Timing: each measurement runs in its own child process (a crash or a missing package fails that
row only). The child prepares the input, then times REPEAT calls (--repeat, else $REPEAT, else 5)
of the library function alone with time.perf_counter, each on a fresh copy of the input (mesh
objects built from numpy before the clock starts): file loading, conversions and the
distance measurement below are not timed. seconds_median is the median of the REPEAT runs,
seconds_all lists them all; cpu_per_wall is the process's CPU time over wall time during the
timed calls (about 1 for single-threaded code).

Surface distance (rms_rel, hausdorff_rel), between the input mesh A and the output mesh B:
  * Both are taken as triangle meshes (quads fan-split); unreferenced vertices play no part.
  * --samples points (default 200,000) are drawn area-uniformly on each surface with numpy's
    default_rng (seed 1 on A, 2 on B): a triangle is chosen with probability proportional to
    its area, and a uniform point in it with the square-root rule
    p = (1 - sqrt(r1)) a + sqrt(r1) (1 - r2) b + sqrt(r1) r2 c.
  * Each sample's distance to the other surface is the exact point-to-triangle closest-point
    distance (point_cloud_utils.closest_points_on_mesh; libigl's AABB tree inside).
  * rms = sqrt(mean(d^2)) over the pooled 2 x samples distances (A->B and B->A);
    hausdorff = their maximum (a sampled estimate: a lower bound of the true Hausdorff
    distance). Both are divided by the diagonal of the bounding box of A's referenced vertices.
For subdivision the same numbers against the input measure how far the limit surface moves
from the control mesh, and rms_rel_vs_ref / hausdorff_rel_vs_ref measure the output against the
reference tool's output (libigl for Loop, OpenSubdiv for Catmull-Clark): about 0 when two tools
compute the same surface. When --tools leaves the reference tool out, it still runs once,
untimed and not reported, to give the others their vs-ref numbers (a line "reference only" on
stderr).

Output: the machine (CPUs, CPU model, load average) and a markdown table on stdout, or with
--json one JSON object per measurement per line on stdout (the table then goes to stderr) with
tool, task, mesh, input_faces, output_faces, seconds_median, seconds_all, rms_rel,
hausdorff_rel and more (levels or target_fraction and target_faces, output_vertices, version,
api, cpu_per_wall, for luxel seconds_wall_median, seconds_wall_all (the table's "whole cmd
s"), luxel_json (its last JSON line), luxel_binary and luxel_binary_mtime, other_cpus_busy
(the table's "others": how many CPUs other processes kept busy, on average, while the
measurement's child process ran, from /proc/stat less the child's own CPU time; near 0 on a
quiet machine, and anything near or above nproc - 1 makes the times unreliable),
load_avg_1min_before, rms_rel_vs_ref, hausdorff_rel_vs_ref, ref_tool, note, error, machine).
A failed
measurement has "error" set (and a line under the table). --keep DIR writes each output mesh to
DIR/<task>-<mesh>-<tool>.npz (V, F; Q for quads), e.g. to compare luxel's results with.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

LOOP_MESH = "stanford-bunny.obj"
CC_MESH = "spot-quadrangulated.obj"
SIMPLIFY_MESHES = ("stanford-bunny.obj", "ogre.obj")
SIMPLIFY_FRACTIONS = (0.1, 0.01)
LEVELS = 3
LUXEL = os.path.abspath(os.environ.get("LUXEL") or os.path.join(ROOT, "target", "release", "luxel"))

TOOLS = {
    # task: tools in run order; the first one is the reference surface for subdivision.
    "loop": ("libigl", "open3d", "pymeshlab", "trimesh", "luxel"),
    "catmull-clark": ("pyopensubdiv-c", "pyopensubdiv", "pymeshlab", "luxel"),
    "simplify": ("meshoptimizer", "fast-simplification", "libigl-qslim", "libigl-decimate",
                 "pymeshlab", "open3d", "luxel"),
}
DIST = {
    "libigl": "libigl", "libigl-qslim": "libigl", "libigl-decimate": "libigl",
    "open3d": "open3d", "pymeshlab": "pymeshlab", "trimesh": "trimesh",
    "pyopensubdiv": "pyOpenSubdiv", "pyopensubdiv-c": "pyOpenSubdiv",
    "meshoptimizer": "meshoptimizer", "fast-simplification": "fast_simplification",
}


# ---------------------------------------------------------------------------------------------
# Input


def load_obj_polygons(path):
    """Read an OBJ file's `v` and `f` lines; return (V float32 Nx3, list of faces as int lists).

    Same rules as accel/meshio.py: corners `v`, `v/vt`, `v//vn`, `v/vt/vn`; 1-based indices, a
    negative one counting back from the last vertex read; `#` comments; a trailing backslash
    continues the line. Everything else is skipped.
    """
    positions, faces = [], []
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        pending = ""
        for lineno, raw in enumerate(f, 1):
            line = raw.rstrip("\r\n")
            if line.endswith("\\"):
                pending += line[:-1] + " "
                continue
            line, pending = pending + line, ""
            line = line.split("#", 1)[0]
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                positions.append((float(parts[1]), float(parts[2]), float(parts[3])))
            elif parts[0] == "f":
                n = len(positions)
                face = []
                for tok in parts[1:]:
                    i = int(tok.split("/", 1)[0])
                    i = i - 1 if i > 0 else i + n
                    if not 0 <= i < n:
                        raise ValueError(f"{path}:{lineno}: vertex index {tok} out of range")
                    face.append(i)
                if len(face) < 3:
                    raise ValueError(f"{path}:{lineno}: a face needs at least 3 corners")
                faces.append(face)
    V = np.asarray(positions, dtype=np.float64).reshape(-1, 3).astype(np.float32)
    return V, faces


class Mesh:
    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        self.V, self.faces = load_obj_polygons(path)
        arity = {len(f) for f in self.faces}
        self.quads = np.asarray(self.faces, np.int64) if arity == {4} else None
        self.tris = fan(self.faces)


def fan(faces):
    tris = [(f[0], f[k], f[k + 1]) for f in faces for k in range(1, len(f) - 1)]
    return np.asarray(tris, np.int64).reshape(-1, 3)


def quads_to_tris(Q):
    Q = np.asarray(Q, np.int64)
    return np.concatenate([Q[:, [0, 1, 2]], Q[:, [0, 2, 3]]])


def version(dist):
    from importlib.metadata import version as v
    try:
        return v(dist)
    except Exception:
        return None


# ---------------------------------------------------------------------------------------------
# Peers. Each factory returns (setup, run, finish, info): setup() builds the untimed input of
# one run, run(state) is the timed call, finish(result) -> dict(V=, F= triangles, Q= quads or
# None, output_faces=, extra fields).


def pymeshlab_mesh(V, faces=None, tris=None):
    import pymeshlab as ml
    if faces is not None:
        return ml.Mesh(np.asarray(V, np.float64), [np.asarray(f, np.uint32) for f in faces])
    return ml.Mesh(np.asarray(V, np.float64), np.asarray(tris, np.int32))


def o3d_mesh(V, F):
    import open3d as o3d
    return o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(V, np.float64)),
                                     o3d.utility.Vector3iVector(np.asarray(F, np.int32)))


def peer_loop(tool, m, levels):
    if tool == "libigl":
        import igl
        V = np.ascontiguousarray(m.V, np.float64)
        F = np.ascontiguousarray(m.tris, np.int64)
        return (lambda: None, lambda _: igl.loop(V, F, number_of_subdivs=levels),
                lambda r: dict(V=r[0], F=r[1]),
                dict(api=f"igl.loop(V, F, number_of_subdivs={levels})"))
    if tool == "open3d":
        base = o3d_mesh(m.V, m.tris)
        import open3d as o3d
        return (lambda: o3d.geometry.TriangleMesh(base),
                lambda mesh: mesh.subdivide_loop(number_of_iterations=levels),
                lambda r: dict(V=np.asarray(r.vertices), F=np.asarray(r.triangles)),
                dict(api=f"TriangleMesh.subdivide_loop(number_of_iterations={levels})"))
    if tool == "pymeshlab":
        import pymeshlab as ml

        def setup():
            ms = ml.MeshSet()
            ms.add_mesh(pymeshlab_mesh(m.V, tris=m.tris))
            return ms

        def run(ms):
            ms.meshing_surface_subdivision_loop(loopweight="Loop", iterations=levels,
                                                threshold=ml.PercentageValue(0))
            return ms

        def finish(ms):
            cm = ms.current_mesh()
            return dict(V=cm.vertex_matrix(), F=cm.face_matrix())
        return (setup, run, finish,
                dict(api=f"meshing_surface_subdivision_loop(loopweight='Loop', "
                         f"iterations={levels}, threshold=PercentageValue(0))"))
    if tool == "trimesh":
        import trimesh.remesh
        used = np.unique(m.tris)
        remap = np.full(len(m.V), -1, np.int64)
        remap[used] = np.arange(len(used))
        V = np.ascontiguousarray(m.V[used], np.float64)
        F = remap[m.tris]
        note = (f"{len(m.V) - len(used)} unreferenced vertices removed first (untimed)"
                if len(used) < len(m.V) else None)
        return (lambda: None, lambda _: trimesh.remesh.subdivide_loop(V, F, iterations=levels),
                lambda r: dict(V=r[0], F=r[1]),
                dict(api=f"trimesh.remesh.subdivide_loop(V, F, iterations={levels})", note=note))
    raise KeyError(tool)


def opensubdiv_c(V, Q, levels):
    """Refine with pyOpenSubdiv's C functions on numpy buffers: returns (vertices, quads)."""
    import ctypes
    from pyOpenSubdiv.clib import load_library
    lib = load_library.load_library()
    lib.subdivider_settings.argtypes = [ctypes.c_int, ctypes.c_int]
    lib.subdivider_refine_topology.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_void_p,
                                               ctypes.c_void_p, ctypes.c_void_p]
    for fn in ("nn_verts", "nn_faces"):
        getattr(lib, fn).restype = ctypes.c_int
    lib.new_vertices.argtypes = [ctypes.c_void_p]
    lib.new_faces.argtypes = [ctypes.c_void_p]
    Vf = np.ascontiguousarray(V, np.float32)
    fv = np.ascontiguousarray(np.asarray(Q).ravel(), np.int32)
    vpf = np.full(len(Q), 4, np.int32)

    def run(_):
        lib.subdivider_settings(levels, 0)
        lib.subdivider_refine_topology(len(Vf), len(vpf), Vf.ctypes.data, fv.ctypes.data,
                                       vpf.ctypes.data)
        NV = np.empty((lib.nn_verts(), 3), np.float32)
        NQ = np.empty((lib.nn_faces(), 4), np.int32)
        lib.new_vertices(NV.ctypes.data)
        lib.new_faces(NQ.ctypes.data)
        return NV, NQ
    return run


def peer_cc(tool, m, levels):
    if m.quads is None:
        raise ValueError(f"{m.name} is not a pure quad mesh")
    if tool == "pyopensubdiv-c":
        return (lambda: None, opensubdiv_c(m.V, m.quads, levels),
                lambda r: dict(V=r[0], Q=r[1]),
                dict(api="pyOpenSubdiv clib: subdivider_settings(3, 0), "
                         "subdivider_refine_topology(...), new_vertices, new_faces "
                         "(numpy buffers)",
                     note="OpenSubdiv 3.4.4 built -O0 in the wheel"))
    if tool == "pyopensubdiv":
        from pyOpenSubdiv.pysubdivision import pysubdivide
        verts = m.V.tolist()
        faces = m.quads.tolist()
        face_verts = m.quads.ravel().tolist()
        per_face = [4] * len(faces)
        return (lambda: None,
                lambda _: pysubdivide(levels, verts, faces, face_verts, per_face),
                lambda r: dict(V=np.asarray(r["vertices"]), Q=np.asarray(r["faces"])),
                dict(api=f"pysubdivide({levels}, verts, faces, faceVerts, vertsPerFace) "
                         "(Python lists)",
                     note="OpenSubdiv 3.4.4 built -O0 in the wheel"))
    if tool == "pymeshlab":
        import pymeshlab as ml

        def setup():
            ms = ml.MeshSet()
            ms.add_mesh(pymeshlab_mesh(m.V, faces=m.quads))
            return ms

        def run(ms):
            ms.meshing_surface_subdivision_catmull_clark(iterations=levels)
            return ms

        def finish(ms):
            cm = ms.current_mesh()
            polys = cm.polygonal_face_list()
            arity = {len(p) for p in polys}
            out = dict(V=cm.vertex_matrix(), F=cm.face_matrix())
            if arity == {4}:
                out["Q"] = np.asarray(polys, np.int64)
            else:
                out["output_faces"] = len(polys)
                out["note"] = f"output polygons of {sorted(arity)} corners"
            return out
        return (setup, run, finish,
                dict(api=f"meshing_surface_subdivision_catmull_clark(iterations={levels})"))
    raise KeyError(tool)


def peer_simplify(tool, m, target):
    V32 = np.ascontiguousarray(m.V, np.float32)
    V64 = np.ascontiguousarray(m.V, np.float64)
    F = m.tris
    if tool == "meshoptimizer":
        import meshoptimizer
        idx = np.ascontiguousarray(F.ravel(), np.uint32)
        err = np.zeros(1, np.float32)

        def run(dst):
            return dst, meshoptimizer.simplify(dst, idx, V32, target_index_count=3 * target,
                                               target_error=1.0, options=0, result_error=err)

        def finish(r):
            dst, n = r
            return dict(V=V32, F=dst[:n].reshape(-1, 3).astype(np.int64),
                        meshopt_result_error=float(err[0]))
        return (lambda: np.empty_like(idx), run, finish,
                dict(api=f"meshoptimizer.simplify(dst, indices, V, target_index_count=3*{target},"
                         f" target_error=1.0, options=0)"))
    if tool == "fast-simplification":
        import fast_simplification
        F32 = np.ascontiguousarray(F, np.int32)
        return (lambda: None,
                lambda _: fast_simplification.simplify(V64, F32, target_count=target),
                lambda r: dict(V=r[0], F=r[1]),
                dict(api=f"fast_simplification.simplify(V, F, target_count={target})"))
    if tool in ("libigl-qslim", "libigl-decimate"):
        import igl
        fn = igl.qslim if tool == "libigl-qslim" else igl.decimate
        Vf = np.asfortranarray(V64)
        Ff = np.asfortranarray(F, np.int32)
        note = ("quadric error metric" if tool == "libigl-qslim"
                else "shortest edge first, midpoint placement")
        return (lambda: None, lambda _: fn(Vf, Ff, target),
                lambda r: dict(V=r[0], F=r[1]),
                dict(api=f"igl.{fn.__name__}(V, F, max_m={target})", note=note))
    if tool == "pymeshlab":
        def setup():
            import pymeshlab as ml
            ms = ml.MeshSet()
            ms.add_mesh(pymeshlab_mesh(m.V, tris=F))
            return ms

        def run(ms):
            ms.meshing_decimation_quadric_edge_collapse(targetfacenum=target)
            return ms

        def finish(ms):
            cm = ms.current_mesh()
            return dict(V=cm.vertex_matrix(), F=cm.face_matrix())
        return (setup, run, finish,
                dict(api=f"meshing_decimation_quadric_edge_collapse(targetfacenum={target})"))
    if tool == "open3d":
        import open3d as o3d
        base = o3d_mesh(V64, F)
        return (lambda: o3d.geometry.TriangleMesh(base),
                lambda mesh: mesh.simplify_quadric_decimation(target_number_of_triangles=target),
                lambda r: dict(V=np.asarray(r.vertices), F=np.asarray(r.triangles)),
                dict(api=f"TriangleMesh.simplify_quadric_decimation("
                         f"target_number_of_triangles={target})"))
    raise KeyError(tool)


# ---------------------------------------------------------------------------------------------
# luxel: the command-line tool on the same OBJ files, timed by the "seconds" it reports.


PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
             "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
             "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
             "float64": "f8"}


def read_ply(path):
    """Read a binary little-endian PLY file: return (V float64 Nx3, faces).

    faces is an int64 array Mx3 or Mx4 when every face has 3 or 4 corners, else a list of lists.
    Properties other than x, y, z and the face list (u, v, normals, ...) are read and dropped.
    """
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"{path}: not a PLY file")
    body = data.index(b"\n", end) + 1
    elements, fmt = [], None
    for line in data[:end].decode("ascii", "replace").splitlines():
        w = line.split()
        if not w or w[0] in ("ply", "comment", "obj_info"):
            continue
        if w[0] == "format":
            fmt = w[1]
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            props = elements[-1][2]
            if w[1] == "list":
                props.append((w[4], "<" + PLY_TYPES[w[2]], "<" + PLY_TYPES[w[3]]))
            else:
                props.append((w[2], "<" + PLY_TYPES[w[1]], None))
    if fmt != "binary_little_endian":
        raise ValueError(f"{path}: PLY format {fmt} (only binary_little_endian is read here)")
    off, V, faces = body, None, None
    for name, count, props in elements:
        lists = [p for p in props if p[2] is not None]
        if not lists:
            dt = np.dtype([(p[0], p[1]) for p in props])
            arr = np.frombuffer(data, dt, count, off)
            off += count * dt.itemsize
            if name == "vertex":
                V = np.stack([arr["x"], arr["y"], arr["z"]], axis=1).astype(np.float64)
            continue
        # Assume every record has the list lengths of the first one, check, else read slowly.
        fields, pos = [], off
        for pname, t, item in props:
            fields.append((pname, t) if item is None else (pname + "_n", t))
            if item is not None:
                n = int(np.frombuffer(data, t, 1, pos)[0]) if count else 0
                fields.append((pname, item, (n,)))
                pos += np.dtype(t).itemsize + n * np.dtype(item).itemsize
            else:
                pos += np.dtype(t).itemsize
        dt = np.dtype(fields)
        arr = None
        if off + count * dt.itemsize <= len(data):
            arr = np.frombuffer(data, dt, count, off)
            n0 = {p[0]: arr.dtype[p[0]].shape[0] for p in lists}
            if not all((arr[p[0] + "_n"] == n0[p[0]]).all() for p in lists):
                arr = None
        if arr is not None:
            off += count * dt.itemsize
            if name == "face":
                key = "vertex_indices" if "vertex_indices" in arr.dtype.names else lists[0][0]
                faces = np.asarray(arr[key], np.int64)
            continue
        rows = []
        for _ in range(count):
            rec = {}
            for pname, t, item in props:
                v = np.frombuffer(data, t, 1, off)[0]
                off += np.dtype(t).itemsize
                if item is not None:
                    n = int(v)
                    v = np.frombuffer(data, item, n, off).astype(np.int64).tolist()
                    off += n * np.dtype(item).itemsize
                rec[pname] = v
            rows.append(rec)
        if name == "face":
            key = "vertex_indices" if rows and "vertex_indices" in rows[0] else lists[0][0]
            faces = [r[key] for r in rows]
    if V is None or faces is None:
        raise ValueError(f"{path}: no vertex or face element")
    return V, faces


def luxel_version():
    if not os.path.isfile(LUXEL):
        raise FileNotFoundError(f"luxel binary {LUXEL} not found (build it with cargo build "
                                "--release, or set LUXEL=/path/to/luxel)")
    out = subprocess.run([LUXEL, "--version"], capture_output=True, text=True, check=True)
    return out.stdout.split()[-1] if out.stdout.split() else None


def peer_luxel(task, m, spec):
    """luxel on the OBJ file: run() returns (JSON dict, its seconds); the parent times the wall."""
    work = tempfile.mkdtemp(prefix="luxel-out-")
    out_path = os.path.join(work, "out.ply")
    if task == "simplify":
        args = ["mesh", "simplify", m.path, out_path, "--faces", str(spec["target_faces"])]
    else:
        scheme = "loop" if task == "loop" else "catmull-clark"
        args = ["mesh", "subdivide", m.path, out_path, "--scheme", scheme,
                "--levels", str(spec["levels"])]
    cmd = [LUXEL] + args + ["--json", "-q"]

    def setup():
        if os.path.exists(out_path):
            os.remove(out_path)  # each run writes a new file

    def run(_):
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if p.returncode != 0:
            raise RuntimeError(f"luxel exited with status {p.returncode}: "
                               + p.stderr.decode(errors="replace").strip()[-1000:])
        lines = [ln for ln in p.stdout.decode().splitlines() if ln.strip()]
        js = json.loads(lines[-1])
        return js, float(js["seconds"])

    def finish(js):
        try:
            V, faces = read_ply(out_path)
        finally:
            import shutil
            shutil.rmtree(work, ignore_errors=True)
        r = dict(V=V, luxel_json=js)
        if isinstance(faces, list):
            r["F"] = fan(faces)
            r["output_faces"] = len(faces)
            r["note"] = f"output polygons of {sorted({len(f) for f in faces})} corners"
        elif faces.shape[1] == 4:
            r["Q"] = faces
        else:
            r["F"] = faces
        n = len(faces)
        if js.get("faces_after") is not None and js["faces_after"] != n:
            r["note"] = f"JSON faces_after {js['faces_after']} but the PLY has {n} faces"
        if task == "catmull-clark":
            r["note"] = ((r.get("note") + "; ") if r.get("note") else "") + (
                "carries the OBJ's UVs along (the others get positions only); the PLY's "
                "vertices are split at UV seams")
        return r
    shown = " ".join(os.path.basename(a) if a in (m.path, out_path) else a for a in args)
    return (setup, run, finish,
            dict(api=f"luxel {shown} --json -q", self_timed=True, luxel_binary=LUXEL,
                 luxel_binary_mtime=time.strftime("%Y-%m-%d %H:%M:%S",
                                                  time.localtime(os.path.getmtime(LUXEL)))))


# ---------------------------------------------------------------------------------------------
# Surface distance (method in the module docstring).


def sample_surface(V, F, n, seed):
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    total = area.sum()
    if not total > 0:
        raise ValueError("surface has no area")
    rng = np.random.default_rng(seed)
    fi = rng.choice(len(F), size=n, p=area / total)
    s = np.sqrt(rng.random(n))[:, None]
    t = rng.random(n)[:, None]
    return (1 - s) * a[fi] + s * (1 - t) * b[fi] + s * t * c[fi]


def point_to_mesh(P, V, F):
    P = np.ascontiguousarray(P, np.float64)
    V = np.ascontiguousarray(V, np.float64)
    try:
        import point_cloud_utils as pcu
        d, _, _ = pcu.closest_points_on_mesh(P, V, np.ascontiguousarray(F, np.int32))
        return np.asarray(d, np.float64)
    except ImportError:
        import igl
        sq, _, _ = igl.point_mesh_squared_distance(P, V, np.ascontiguousarray(F, np.int64))
        return np.sqrt(sq)


def surface_distance(VA, FA, VB, FB, samples, diag):
    """(rms, hausdorff) between triangle meshes A and B, both divided by diag."""
    pa = sample_surface(VA, FA, samples, seed=1)
    pb = sample_surface(VB, FB, samples, seed=2)
    d = np.concatenate([point_to_mesh(pa, VB, FB), point_to_mesh(pb, VA, FA)])
    return float(np.sqrt(np.mean(d * d)) / diag), float(d.max() / diag)


def bbox_diagonal(V, F):
    used = np.asarray(V, np.float64)[np.unique(np.asarray(F))]
    return float(np.linalg.norm(used.max(0) - used.min(0)))


# ---------------------------------------------------------------------------------------------
# Child: one measurement.


def child(spec_path, result_path):
    with open(spec_path) as f:
        spec = json.load(f)
    # MeshLab's filters print progress on stdout (the parent discards the child's stdout).
    res = dict(tool=spec["tool"], task=spec["task"], mesh=spec["mesh"])
    try:
        res.update(measure(spec))
    except BaseException as e:  # noqa: BLE001 - report whatever the peer raised
        res["error"] = f"{type(e).__name__}: {e}".strip()
        res["traceback"] = traceback.format_exc(limit=6)
    with open(result_path, "w") as f:
        json.dump(res, f)


def measure(spec):
    m = Mesh(spec["mesh_path"])
    task, tool, repeat = spec["task"], spec["tool"], spec["repeat"]
    out = dict(version=luxel_version() if tool == "luxel" else version(DIST[tool]))
    if task == "loop":
        out.update(levels=spec["levels"], input_faces=len(m.tris))
    elif task == "catmull-clark":
        out.update(levels=spec["levels"],
                   input_faces=len(m.quads) if m.quads is not None else len(m.faces))
    else:
        out.update(target_fraction=spec["target_fraction"], target_faces=spec["target_faces"],
                   input_faces=len(m.tris))
    if tool == "luxel":
        setup, run, finish, info = peer_luxel(task, m, spec)
    elif task == "loop":
        setup, run, finish, info = peer_loop(tool, m, spec["levels"])
    elif task == "catmull-clark":
        setup, run, finish, info = peer_cc(tool, m, spec["levels"])
    else:
        setup, run, finish, info = peer_simplify(tool, m, spec["target_faces"])
    # self_timed: run() returns (result, seconds it measured itself); the wall time around the
    # call is kept apart (seconds_wall_*).
    self_timed = info.pop("self_timed", False)
    out.update(info)
    secs, walls, cpu = [], [], 0.0
    result = None
    for _ in range(repeat):
        state = setup()
        result = None  # free the previous output before the next run
        c0 = time.process_time() + children_cpu_seconds()
        t0 = time.perf_counter()
        result = run(state)
        t1 = time.perf_counter()
        cpu += time.process_time() + children_cpu_seconds() - c0
        walls.append(t1 - t0)
        if self_timed:
            result, s = result
            secs.append(s)
        else:
            secs.append(t1 - t0)
    out["seconds_median"] = statistics.median(secs)
    out["seconds_all"] = secs
    if self_timed:
        out["seconds_wall_median"] = statistics.median(walls)
        out["seconds_wall_all"] = walls
    out["cpu_per_wall"] = cpu / sum(walls) if sum(walls) > 0 else None
    r = finish(result)
    Vout = np.asarray(r.pop("V"), np.float64)
    Q = r.pop("Q", None)
    F = quads_to_tris(Q) if Q is not None else np.asarray(r.pop("F"), np.int64).reshape(-1, 3)
    r.pop("F", None)
    out["output_faces"] = r.pop("output_faces", len(Q) if Q is not None else len(F))
    out["output_vertices"] = len(Vout)
    if "note" in r and out.get("note"):
        out["note"] = out["note"] + "; " + r.pop("note")
    out.update(r)
    if out["output_faces"] == 0 or len(F) == 0:
        out["error"] = "empty output mesh"
        if tool.startswith("libigl-"):
            out["error"] += (" (libigl's decimate and qslim give none when they reject the input,"
                             " e.g. a mesh with non-manifold vertices)")
        return out
    if spec.get("keep"):
        arrays = dict(V=Vout, F=F) if Q is None else dict(V=Vout, F=F, Q=Q)
        np.savez(spec["keep"], **arrays)
    if spec.get("save_ref"):
        np.savez(spec["save_ref"], V=Vout, F=F)
    if spec["samples"] > 0:
        diag = bbox_diagonal(m.V, m.tris)
        out["rms_rel"], out["hausdorff_rel"] = surface_distance(m.V, m.tris, Vout, F,
                                                                spec["samples"], diag)
        if spec.get("ref") and os.path.exists(spec["ref"]):
            ref = np.load(spec["ref"])
            out["ref_tool"] = spec["ref_tool"]
            out["rms_rel_vs_ref"], out["hausdorff_rel_vs_ref"] = surface_distance(
                ref["V"], ref["F"], Vout, F, spec["samples"], diag)
    return out


# ---------------------------------------------------------------------------------------------
# Parent.


def machine():
    model = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        ncpu = len(os.sched_getaffinity(0))
    except AttributeError:
        ncpu = os.cpu_count()
    return dict(nproc=ncpu, cpu_model=model or platform.processor(),
                python=platform.python_version(), numpy=np.__version__,
                date=time.strftime("%Y-%m-%d"))


def busy_cpu_seconds():
    """CPU seconds all processes of the machine spent busy so far (/proc/stat), or None."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal ...: all but idle and iowait.
    busy = sum(fields[:8]) - fields[3] - fields[4]
    return busy / os.sysconf("SC_CLK_TCK")


def children_cpu_seconds():
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def plan(args, meshes_dir, work):
    specs = []
    tasks = args.tasks.split(",")
    tools = set(args.tools.split(",")) if args.tools else None

    def add(task, mesh, extra, ref_key=None):
        path = os.path.join(meshes_dir, mesh)
        order = [t for t in TOOLS[task] if tools is None or t in tools]
        ref_tool = TOOLS[task][0] if ref_key else None
        if ref_key and not args.no_distances and order and ref_tool not in order:
            # The reference surface for the others' vs-ref numbers: once, untimed, no row.
            specs.append(dict(task=task, tool=ref_tool, mesh=mesh, mesh_path=path, repeat=1,
                              samples=0, ref_only=True,
                              save_ref=os.path.join(work, f"ref-{ref_key}.npz"), **extra))
        for tool in order:
            s = dict(task=task, tool=tool, mesh=mesh, mesh_path=path, repeat=args.repeat,
                     samples=0 if args.no_distances else args.samples, **extra)
            label = f"{task}-{extra.get('levels', '')}{extra.get('target_fraction', '')}"
            if args.keep:
                s["keep"] = os.path.join(args.keep, f"{label}-{mesh[:-4]}-{tool}.npz")
            if ref_key and not args.no_distances:
                ref_path = os.path.join(work, f"ref-{ref_key}.npz")
                if tool == ref_tool:
                    s["save_ref"] = ref_path
                else:
                    s["ref"], s["ref_tool"] = ref_path, ref_tool
            specs.append(s)

    for task in tasks:
        if task == "loop":
            add("loop", LOOP_MESH, dict(levels=LEVELS), ref_key="loop")
        elif task == "catmull-clark":
            add("catmull-clark", CC_MESH, dict(levels=LEVELS), ref_key="cc")
        elif task == "simplify":
            for mesh in SIMPLIFY_MESHES:
                n = len(Mesh(os.path.join(meshes_dir, mesh)).tris)
                for frac in SIMPLIFY_FRACTIONS:
                    add("simplify", mesh, dict(target_fraction=frac,
                                               target_faces=int(round(frac * n))))
        else:
            sys.exit(f"peers.py: unknown task {task!r} (loop, catmull-clark, simplify)")
    return specs


def run_child(spec, work, i, timeout):
    spec_path = os.path.join(work, f"spec{i}.json")
    res_path = os.path.join(work, f"res{i}.json")
    with open(spec_path, "w") as f:
        json.dump(spec, f)
    base = dict(tool=spec["tool"], task=spec["task"], mesh=spec["mesh"])
    try:
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", spec_path,
                            res_path], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return dict(base, error=f"timed out after {timeout} s")
    if os.path.exists(res_path):
        with open(res_path) as f:
            res = json.load(f)
        if res.get("error"):
            res["stderr_tail"] = p.stderr.decode(errors="replace")[-2000:]
        return res
    tail = p.stderr.decode(errors="replace").strip().splitlines()[-5:]
    how = f"signal {-p.returncode}" if p.returncode < 0 else f"exit status {p.returncode}"
    return dict(base, error=f"child process died ({how}): " + " | ".join(tail))


def fmt(x, spec):
    return "–" if x is None else format(x, spec)


def table(rows):
    head = ("| task | mesh | tool | version | in faces | target | out faces | median s "
            "| runs min–max s | whole cmd s | CPU/wall | others | RMS/diag | Hausdorff/diag "
            "| vs ref RMS | vs ref Hd |")
    lines = [head, "|" + "---|" * 16]
    for r in rows:
        if r["task"] == "simplify":
            task = f"simplify {r.get('target_fraction', 0) * 100:g}%"
        else:
            task = f"{r['task']} ×{r.get('levels', LEVELS)}"
        secs = r.get("seconds_all") or []
        span = f"{min(secs):.3f}–{max(secs):.3f}" if secs else "–"
        out = r.get("output_faces")
        if r.get("error"):
            out = f"{out if out is not None else '–'} (failed)"
        lines.append("| " + " | ".join([
            task, r["mesh"], r["tool"], str(r.get("version") or "–"),
            fmt(r.get("input_faces"), ","), fmt(r.get("target_faces"), ","),
            out if isinstance(out, str) else fmt(out, ","),
            fmt(r.get("seconds_median"), ".3f"), span, fmt(r.get("seconds_wall_median"), ".3f"),
            fmt(r.get("cpu_per_wall"), ".2f"),
            fmt(r.get("other_cpus_busy"), ".2f"),
            fmt(r.get("rms_rel"), ".2e"), fmt(r.get("hausdorff_rel"), ".2e"),
            fmt(r.get("rms_rel_vs_ref"), ".2e"), fmt(r.get("hausdorff_rel_vs_ref"), ".2e"),
        ]) + " |")
    return "\n".join(lines)


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        child(sys.argv[2], sys.argv[3])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true",
                    help="one JSON object per measurement per line on stdout (table on stderr)")
    ap.add_argument("--repeat", type=int, default=int(os.environ.get("REPEAT", "5")))
    ap.add_argument("--tasks", default="loop,catmull-clark,simplify")
    ap.add_argument("--tools", default=None, help="comma-separated tool ids (default: all)")
    ap.add_argument("--meshes-dir", default=os.path.join(
        os.environ.get("LUXEL_SHARED_DATA", os.path.join(ROOT, "..", "shared", "data")),
        "meshes"))
    ap.add_argument("--samples", type=int, default=int(os.environ.get("SAMPLES", "200000")))
    ap.add_argument("--no-distances", action="store_true")
    ap.add_argument("--keep", default=None, help="write output meshes to DIR/*.npz")
    ap.add_argument("--timeout", type=int, default=int(os.environ.get("CHILD_TIMEOUT", "3600")),
                    help="seconds per measurement")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    need = ([LOOP_MESH] if "loop" in args.tasks else []) + \
        ([CC_MESH] if "catmull-clark" in args.tasks else []) + \
        (list(SIMPLIFY_MESHES) if "simplify" in args.tasks else [])
    missing = [n for n in need if not os.path.isfile(os.path.join(args.meshes_dir, n))]
    if missing:
        sys.exit(f"peers.py: {', '.join(missing)} not found in {args.meshes_dir} "
                 "(set LUXEL_SHARED_DATA or --meshes-dir)")
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
    info = sys.stderr if args.json else sys.stdout
    mach = machine()
    load0 = os.getloadavg()
    print(f"machine: {mach['nproc']} CPUs, {mach['cpu_model']}; Python {mach['python']}, "
          f"numpy {mach['numpy']}; {mach['date']}; load average {load0[0]:.2f} "
          f"{load0[1]:.2f} {load0[2]:.2f}; repeat {args.repeat}, samples {args.samples}",
          file=info, flush=True)
    rows, ref_failed = [], []
    with tempfile.TemporaryDirectory(prefix="luxel-mesh-peers-") as work:
        specs = plan(args, args.meshes_dir, work)
        for i, spec in enumerate(specs):
            t0 = time.perf_counter()
            load = os.getloadavg()[0]
            busy0, kids0 = busy_cpu_seconds(), children_cpu_seconds()
            r = run_child(spec, work, i, args.timeout)
            wall = time.perf_counter() - t0
            busy1, kids1 = busy_cpu_seconds(), children_cpu_seconds()
            if spec.get("ref_only"):
                status = (f"failed: {r['error']}" if r.get("error")
                          else f"{r['seconds_median']:.3f} s")
                print(f"  [{i + 1}/{len(specs)}] {r['task']} {r['mesh']} {r['tool']}: reference "
                      f"only (untimed, no row), {status}", file=sys.stderr, flush=True)
                if r.get("error"):
                    ref_failed.append(r)
                continue
            r["machine"] = mach
            r["load_avg_1min_before"] = round(load, 2)
            if busy0 is not None and busy1 is not None and wall > 0:
                r["other_cpus_busy"] = round(max(0.0, (busy1 - busy0) - (kids1 - kids0)) / wall, 2)
            rows.append(r)
            status = (f"failed: {r['error']}" if r.get("error")
                      else f"{r['seconds_median']:.3f} s, {r['output_faces']} faces")
            print(f"  [{i + 1}/{len(specs)}] {r['task']} {r['mesh']} {r['tool']}"
                  f"{' ' + str(spec.get('target_faces')) if 'target_faces' in spec else ''}: "
                  f"{status} ({time.perf_counter() - t0:.0f} s with setup and distances)",
                  file=sys.stderr, flush=True)
    load1 = os.getloadavg()
    print(file=info)
    print(table(rows), file=info)
    failed = [r for r in rows if r.get("error")]
    if failed or ref_failed:
        print("\nfailed:", file=info)
        for r in failed:
            print(f"  {r['task']} {r['mesh']} {r['tool']}: {r['error']}", file=info)
        for r in ref_failed:
            print(f"  {r['task']} {r['mesh']} {r['tool']} (reference only, so no vs-ref "
                  f"numbers): {r['error']}", file=info)
    print(f"\nload average at the end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}", file=info)
    if args.json:
        for r in rows:
            print(json.dumps(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
