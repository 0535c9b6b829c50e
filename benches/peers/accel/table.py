#!/usr/bin/env python3
"""Print run.sh's side-by-side markdown table from its manifest.

  table.py MANIFEST.tsv

Each manifest line: mesh, kind, luxel bench JSON, peers.py JSON, then one `peer=VERDICT` field
per compare.py run (VERDICT is AGREE or DISAGREE), tab-separated. luxel's JSON is the array
that `luxel bench accel --json` prints (accel, build_ms, mrays_1_thread, mrays_all_threads,
...); peers.py's is the array that `peers.py --json` prints.
"""

import datetime
import json
import os
import platform
import subprocess
import sys


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def fmt(x, digits):
    """`digits` decimals, or three significant ones for small values (0.00123, not 0.00)."""
    if x is None:
        return "–"
    if 0 < abs(x) < 10 ** (1 - digits):
        return f"{x:.3g}"
    return f"{x:.{digits}f}"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    nproc = len(os.sched_getaffinity(0))
    rows = []
    rays = set()
    versions = {}
    with open(sys.argv[1]) as f:
        for line in f:
            fields = line.rstrip("\n").split("\t")
            if len(fields) < 4:
                continue
            mesh, kind, luxel_json, peers_json = fields[:4]
            verdicts = dict(v.split("=", 1) for v in fields[4:] if "=" in v)
            with open(luxel_json) as jf:
                luxel = json.load(jf)
            with open(peers_json) as jf:
                peers = json.load(jf)
            for a in luxel:
                tool = f"luxel {a.get('accel', '?')}"
                threads_all = a.get("threads", nproc)
                rows.append((mesh, kind, tool, 1, a.get("build_ms"), a.get("mrays_1_thread"), ""))
                rows.append((mesh, kind, tool, threads_all, a.get("build_ms"), a.get("mrays_all_threads"), ""))
            for p in peers:
                rays.add(p["rays"])
                versions[p["peer"]] = p.get("version", p["peer"])
                verdict = verdicts.get(p["peer"], "") if p.get("mrays") is not None else "(build only)"
                rows.append((mesh, kind, p["peer"], p["threads"], p["build_ms"], p.get("mrays"), verdict))

    print("| mesh | kind | tool | threads | build ms | Mrays/s | hits vs luxel bvh |")
    print("|---|---|---|---:|---:|---:|---|")
    for mesh, kind, tool, threads, build, mrays, verdict in rows:
        print(f"| {mesh} | {kind} | {tool} | {threads} | {fmt(build, 1)} | {fmt(mrays, 2)} | {verdict} |")
    print()
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rev = "unknown"
    luxel = os.environ.get("LUXEL_BIN", "luxel")
    print(f"- Date: {datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')}; checkout at commit "
          f"{rev}; luxel binary `{luxel}`")
    print(f"- Machine: {nproc} CPUs (`nproc` = {nproc}), `{cpu_model()}`; load average before the runs "
          f"{os.environ.get('LOAD_BEFORE', '?')}")
    print(f"- Rays per cast: {', '.join(str(r) for r in sorted(rays)) or '?'}, written by `luxel bench accel "
          f"--write-rays` and cast by every tool; Mrays/s = rays / median cast time; peers' build = "
          f"median of {os.environ.get('REPEAT', '5')} BVH builds (Embree's scene commit; the binding's "
          f"copy of the triangles into the scene is not counted)")
    print(f"- Peers: {'; '.join(versions.values())}. embreex casts one ray at a time on one thread "
          f"(its process pinned to one CPU, so its 1-thread build is single-threaded too; its "
          f"{nproc}-thread row is Embree's BVH build alone, unpinned); Open3D's RaycastingScene runs "
          f"with nthreads=1 and nthreads=0 (all {nproc} CPUs). Both peers cast from t = 0 (t_min is "
          f"ignored) and Open3D to t = inf (t_max is ignored).")


if __name__ == "__main__":
    main()
