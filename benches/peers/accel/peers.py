#!/usr/bin/env python3
"""Cast the same rays as luxel with Embree through two Python bindings, and time them.

  peers.py RAYS.npy MESH.obj [--json] [--repeat 5] [--hits-dir DIR] [--peers embreex,open3d]

RAYS.npy is N x 6 or N x 8 float32 (ox oy oz dx dy dz [t_min t_max]), as written by
`luxel bench accel --write-rays`. MESH.obj is read with meshio.load_obj (fan triangulation in
file order, as luxel does), so triangle ids match luxel's.

Peers (each runs in its own child process, so that thread limits cannot leak between them):

  embreex  Embree 4 through embreex, `EmbreeScene.run` (a serial per-ray loop over
           rtcIntersect1): single-threaded. The child pins itself to one CPU before it loads
           Embree, so Embree's BVH build (TBB) is single-threaded too. A second, unpinned child
           times the BVH build alone on all CPUs (a row with mrays null).
  open3d   Open3D's `o3d.t.geometry.RaycastingScene` (Embree 4 inside), measured twice: with
           nthreads=1 for the build and the cast, and with nthreads=0 (Open3D's "automatic":
           all CPUs of the process's affinity mask).

Per peer, each of --repeat runs makes a new scene, adds the triangles (`setup_ms`), then casts
one ray: both bindings commit the scene at the first query, which is when Embree builds its BVH
(`build_ms`, the median of that first query's time: Embree's BVH build, comparable to luxel's
build_ms). `build_total_ms` is the median of setup + build; the two differ much for embreex,
whose TriangleMesh copies vertices and indices element by element at Python speed. Cast =
median over --repeat closest-hit casts of all N rays; Mrays/s = N / median seconds. Ray and mesh
loading and numpy/tensor conversion are not timed.

Ray ranges: neither binding lets the caller set t_min (both start rays at t = 0), and Open3D's
cast_rays takes N x 6 rays only (t over [0, inf)). embreex is given t_max (its `dists`); Open3D
casts over [0, inf). luxel's camera and random bench rays have t_min = 0 and t_max = inf, so all
three cast the same rays; a warning is printed when the ray file has other ranges.

embreex timing: its `run(..., output=1)` stores the hit record per ray into arrays that the
Cython code does not type (Python-level stores; 2-10 % slower here), while
`run(..., query='INTERSECT')` (the primitive id only) is a C loop. So `mrays` is measured with
query='INTERSECT' (the same closest-hit traversal, returning only primID), and
`mrays_hit_output` with output=1 (t, u, v, primID, geomID, Ng), which is also the run whose
hits are written with --hits-dir.

--hits-dir DIR writes DIR/<peer>.npz with t (float32, inf on a miss), prim (int64, -1 on a
miss), u, v (float32, Embree's barycentrics: the hit is (1-u-v) p0 + u p1 + v p2; 0 on a miss),
the layout of luxel's `raycast` HITS.npz (compare.py compares two of them).
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from meshio import load_obj, load_rays  # noqa: E402

PEERS = ("embreex", "open3d")


def process_threads():
    """Threads of this process now (TBB's workers stay alive after a parallel run)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("Threads:"):
                return int(line.split()[1])
    return None


def cpu_s():
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def median_s(fn, repeat, usage=None):
    """Median wall time of `repeat` calls of fn, and fn's last result. With a dict `usage`,
    also store there the process's CPU seconds per wall second over those calls (about the
    number of threads that were busy: below the thread count when others share the CPUs)."""
    times = []
    out = None
    c0 = cpu_s()
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    if usage is not None:
        usage["cpu_per_wall"] = (cpu_s() - c0) / sum(times)
    return statistics.median(times), out


def time_builds(make_scene, first_query, repeat):
    """Time `repeat` fresh scenes: make_scene() (new scene + triangles) and first_query(scene)
    (one ray: the commit, i.e. Embree's BVH build). Returns the last scene and a dict with the
    medians in ms, and the CPU seconds per wall second of the commits."""
    setups, commits = [], []
    scene = None
    cpu = 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        scene = make_scene()
        t1 = time.perf_counter()
        c0 = cpu_s()
        first_query(scene)
        c1 = cpu_s()
        t2 = time.perf_counter()
        setups.append(t1 - t0)
        commits.append(t2 - t1)
        cpu += c1 - c0
    return scene, {
        "build_ms": 1e3 * statistics.median(commits),
        "setup_ms": 1e3 * statistics.median(setups),
        "build_total_ms": 1e3 * statistics.median(a + b for a, b in zip(setups, commits)),
        "build_cpu_per_wall": cpu / sum(commits),
    }


def range_warnings(rays, peer, honours_tmax):
    msgs = []
    if np.any(rays[:, 6] != 0):
        msgs.append(f"{peer}: some rays have t_min != 0; {peer} casts them from t = 0")
    if not honours_tmax and np.any(rays[:, 7] != np.inf):
        msgs.append(f"{peer}: some rays have a finite t_max; {peer} casts them to t = inf")
    for m in msgs:
        print("warning: " + m, file=sys.stderr)


def hits_record(prim, t, u, v):
    prim = prim.astype(np.int64)
    miss = prim < 0
    t = t.astype(np.float32).copy()
    u = u.astype(np.float32).copy()
    v = v.astype(np.float32).copy()
    t[miss] = np.inf
    u[miss] = 0.0
    v[miss] = 0.0
    prim[miss] = -1
    return {"t": t, "prim": prim, "u": u, "v": v}


def worker_embreex(rays, vertices, triangles, repeat, hits_out, pin=True):
    """pin=True: one CPU for the whole child (build and cast); pin=False: the BVH build alone,
    on all CPUs (embreex's run() casts on one thread whatever the CPUs)."""
    all_cpus = len(os.sched_getaffinity(0))
    if pin:
        # One CPU before Embree (and its TBB) starts: the BVH build then runs on one thread too.
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    from importlib.metadata import version

    import embreex.mesh_construction as mc
    import embreex.rtcore as rtc
    import embreex.rtcore_scene as rtcs

    n = rays.shape[0]
    org = np.ascontiguousarray(rays[:, 0:3])
    dirs = np.ascontiguousarray(rays[:, 3:6])
    tmax = np.ascontiguousarray(rays[:, 7])
    one_o, one_d = org[:1].copy(), dirs[:1].copy()
    tris = np.ascontiguousarray(triangles.astype(np.int32))

    def make_scene():
        scene = rtcs.EmbreeScene()
        mc.TriangleMesh(scene, vertices, tris)  # the scene keeps the geometry (Embree owns its buffers)
        return scene

    scene, build = time_builds(make_scene, lambda sc: sc.run(one_o, one_d, dists=tmax[:1].copy()), repeat)
    row = {
        "peer": "embreex",
        "version": f"embreex {version('embreex')}, " + " ".join(repr(rtc.EmbreeDevice()).split()),
        "threads": 1 if pin else all_cpus,
        "rays": n,
        **build,
    }
    if not pin:
        row.update({"mrays": None, "note": "BVH build only: embreex's run() casts on one thread"})
        return [row]

    range_warnings(rays, "embreex", honours_tmax=True)
    usage = {}
    cast_s, prim_only = median_s(lambda: scene.run(org, dirs, dists=tmax.copy(), query="INTERSECT"), repeat, usage)
    full_s, res = median_s(lambda: scene.run(org, dirs, dists=tmax.copy(), query="INTERSECT", output=1), repeat)
    if not np.array_equal(prim_only, res["primID"]):
        raise SystemExit("embreex: query='INTERSECT' and output=1 disagree on primID")
    hit = res["primID"] >= 0
    if not np.all(res["geomID"][hit] == 0):
        raise SystemExit("embreex: a hit on a geometry other than 0")
    if hits_out:
        np.savez(hits_out, **hits_record(res["primID"], res["tfar"], res["u"], res["v"]))
    row.update({
        "mrays": n / cast_s / 1e6,
        "mrays_hit_output": n / full_s / 1e6,
        "hits": int(hit.sum()),
        "t_range": "[0, t_max]",
        "cast_cpu_per_wall": usage["cpu_per_wall"],
        "process_threads": process_threads(),
    })
    return [row]


def worker_open3d(rays, vertices, triangles, repeat, hits_out):
    import open3d as o3d

    range_warnings(rays, "open3d", honours_tmax=False)
    n = rays.shape[0]
    vt = o3d.core.Tensor(np.ascontiguousarray(vertices, dtype=np.float32))
    tt = o3d.core.Tensor(np.ascontiguousarray(triangles.astype(np.uint32)))
    rays6 = o3d.core.Tensor(np.ascontiguousarray(rays[:, 0:6]))
    one = o3d.core.Tensor(np.ascontiguousarray(rays[:1, 0:6]))
    all_cpus = len(os.sched_getaffinity(0))
    rows = []
    for nthreads in (1, 0):
        def make_scene():
            scene = o3d.t.geometry.RaycastingScene(nthreads=nthreads)
            scene.add_triangles(vt, tt)
            return scene

        scene, build = time_builds(make_scene, lambda sc: sc.cast_rays(one, nthreads=nthreads), repeat)
        usage = {}
        cast_s, res = median_s(lambda: scene.cast_rays(rays6, nthreads=nthreads), repeat, usage)
        prim = res["primitive_ids"].numpy().astype(np.int64)
        prim[prim == o3d.t.geometry.RaycastingScene.INVALID_ID] = -1
        uv = res["primitive_uvs"].numpy()
        t = res["t_hit"].numpy()
        if nthreads == 0 and hits_out:
            np.savez(hits_out, **hits_record(prim, t, uv[:, 0], uv[:, 1]))
        rows.append({
            "peer": "open3d",
            "version": f"open3d {o3d.__version__}",
            "threads": 1 if nthreads == 1 else all_cpus,
            "nthreads_arg": nthreads,
            "rays": n,
            **build,
            "mrays": n / cast_s / 1e6,
            "hits": int((prim >= 0).sum()),
            "t_range": "[0, inf)",
            "cast_cpu_per_wall": usage["cpu_per_wall"],
            "process_threads": process_threads(),
        })
    return rows


def run_worker(args):
    rays = load_rays(args.rays)
    vertices, triangles = load_obj(args.mesh)
    if args.worker == "embreex":
        rows = worker_embreex(rays, vertices, triangles, args.repeat, args.hits_out, pin=True)
    elif args.worker == "embreex-build":
        rows = worker_embreex(rays, vertices, triangles, args.repeat, None, pin=False)
    else:
        rows = worker_open3d(rays, vertices, triangles, args.repeat, args.hits_out)
    for r in rows:
        r["triangles"] = int(triangles.shape[0])
    print(json.dumps(rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rays", help="N x 6 or N x 8 float32 .npy")
    ap.add_argument("mesh", help="OBJ file")
    ap.add_argument("--json", action="store_true", help="print a JSON array instead of a table")
    ap.add_argument("--repeat", type=int, default=5, help="runs per median (default 5)")
    ap.add_argument("--hits-dir", help="write DIR/<peer>.npz hit files")
    ap.add_argument("--peers", default=",".join(PEERS), help="comma-separated subset of " + ",".join(PEERS))
    ap.add_argument("--worker", choices=PEERS + ("embreex-build",), help=argparse.SUPPRESS)
    ap.add_argument("--hits-out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    if args.worker:
        run_worker(args)
        return

    peers = [p for p in args.peers.split(",") if p]
    for p in peers:
        if p not in PEERS:
            ap.error(f"unknown peer {p!r} (known: {', '.join(PEERS)})")
    if args.hits_dir:
        os.makedirs(args.hits_dir, exist_ok=True)
    rows = []
    workers = []
    for p in peers:
        workers.append((p, p))
        if p == "embreex":
            workers.append((p, "embreex-build"))
    for p, w in workers:
        cmd = [sys.executable, os.path.abspath(__file__), args.rays, args.mesh,
               "--repeat", str(args.repeat), "--worker", w]
        if args.hits_dir and w == p:
            cmd += ["--hits-out", os.path.join(args.hits_dir, p + ".npz")]
        out = subprocess.run(cmd, stdout=subprocess.PIPE, check=True, text=True).stdout
        rows += json.loads(out.strip().splitlines()[-1])

    if args.json:
        print(json.dumps(rows, indent=1))
        return
    n = rows[0]["rays"] if rows else 0
    print(f"{os.path.basename(args.mesh)}, {n} rays from {os.path.basename(args.rays)}, "
          f"median of {args.repeat}")
    print(f"{'peer':<10} {'threads':>7} {'build ms':>9} {'setup ms':>9} {'Mrays/s':>8}  notes")
    for r in rows:
        notes = [f"build CPU/wall {r['build_cpu_per_wall']:.2f}"]
        if "cast_cpu_per_wall" in r:
            notes.append(f"cast CPU/wall {r['cast_cpu_per_wall']:.2f}")
        if "mrays_hit_output" in r:
            notes.append(f"{r['mrays_hit_output']:.2f} Mrays/s with the full hit record (output=1)")
        if r.get("note"):
            notes.append(r["note"])
        mrays = "–" if r["mrays"] is None else f"{r['mrays']:.2f}"
        print(f"{r['peer']:<10} {r['threads']:>7} {r['build_ms']:>9.2f} {r['setup_ms']:>9.2f} "
              f"{mrays:>8}  {'; '.join(notes)}")


if __name__ == "__main__":
    main()
