#!/usr/bin/env python3
"""Compare two closest-hit files ray by ray.

  compare.py A.npz B.npz [--rtol 1e-5] [--atol 0] [--rays RAYS.npy --mesh MESH.obj]
             [--max-miss-disagree 0] [--quiet]

Each file has `t` (inf on a miss; float32 or float64), `prim` (-1 on a miss) and, optionally,
`u` and `v`, one entry per ray in the same order (luxel's `raycast` HITS.npz, peers.py's
--hits-dir files, or shared/data/ref/rays_stanford-bunny_10k.npz; other keys are ignored).

A ray is a miss in a file when its prim is negative or its t is not finite. Reported:
  - how many rays hit in one file and miss in the other (miss disagreements);
  - on rays that hit in both: how many name different triangles, split into ties (|t_a - t_b|
    <= rtol * max(|t_a|, |t_b|): the same hit distance, e.g. a ray through a shared edge or two
    coincident triangles) and real mismatches (the distances differ by more than that);
  - the largest relative t difference over rays that hit in both (and over those that name
    the same triangle);
  - for information only, the largest |u_a - u_b| and |v_a - v_b| on rays that hit the same
    triangle (two tools may name barycentrics differently; this does not fail the check).

With --rays and --mesh (the rays both files were cast with, and the OBJ mesh), a hit whose
t differs by more than the tolerance is also accepted when the difference is within the
conditioning bound of the ray-plane distance t = n.(p - o) / n.d of A's triangle:

    |t_a - t_b| <= 16 u (|o|max + |p|max) / (|d| |cos theta|),   u = 2^-24,

|o|max and |p|max the largest coordinates of the origin and of the triangle's corners, theta
the angle between the ray and the triangle's normal. A grazing ray (|cos theta| ~ 1e-3) has
an ill-conditioned t: rounding the inputs to float32 alone moves it by about u (|o| + |p|) /
|cos theta|, so two exact-within-rounding tools may differ there by more than 1e-5 relative.
Such hits are counted and reported as "grazing", with the smallest |cos theta| among them.

Exit status 0 when the files agree within tolerance: miss disagreements <= --max-miss-disagree
(default 0), no real prim mismatch, and every common hit's relative t difference <= rtol
(default 1e-5), or within the conditioning bound. Exit status 1 otherwise, 2 on unusable input.
"""

import argparse
import sys

import numpy as np


def load(path):
    try:
        d = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise SystemExit(f"compare.py: cannot read {path}: {e}")
    for k in ("t", "prim"):
        if k not in d.files:
            print(f"compare.py: {path} has no '{k}' array (has {', '.join(d.files)})", file=sys.stderr)
            sys.exit(2)
    out = {
        "t": np.asarray(d["t"], dtype=np.float64).ravel(),
        "prim": np.asarray(d["prim"]).astype(np.int64).ravel(),
    }
    for k in ("u", "v"):
        if k in d.files:
            out[k] = np.asarray(d[k], dtype=np.float64).ravel()
    if out["t"].shape != out["prim"].shape:
        print(f"compare.py: {path}: t and prim differ in length", file=sys.stderr)
        sys.exit(2)
    return out


def conditioning_bound(idx, prims, rays, verts, tris):
    """Per ray in idx: 16 u (|o|max + |p|max) / (|d| |cos theta|) for triangle prims[k]."""
    o = rays[idx, 0:3].astype(np.float64)
    d = rays[idx, 3:6].astype(np.float64)
    p = verts[tris[prims]].astype(np.float64)  # k x 3 corners x 3
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nn = np.linalg.norm(n, axis=1)
    dn = np.linalg.norm(d, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.abs(np.einsum("ij,ij->i", n, d)) / (nn * dn)
        scale = np.abs(o).max(axis=1) + np.abs(p).reshape(len(idx), -1).max(axis=1)
        bound = 16.0 * 2.0**-24 * scale / (dn * cos)
    bound[~np.isfinite(bound)] = np.inf
    return bound, cos


def compare(a, b, rtol, atol=0.0, rays=None, mesh=None):
    n = a["t"].shape[0]
    hit_a = (a["prim"] >= 0) & np.isfinite(a["t"])
    hit_b = (b["prim"] >= 0) & np.isfinite(b["t"])
    both = hit_a & hit_b
    ta, tb = a["t"][both], b["t"][both]
    scale = np.maximum(np.abs(ta), np.abs(tb))
    rel = np.abs(ta - tb) / np.where(scale > 0, scale, 1.0)
    same = a["prim"][both] == b["prim"][both]
    # Within tolerance: relative, or absolute (for hits at a tiny t, where a few ulps of the
    # coordinates are a large relative difference).
    close = (rel <= rtol) | (np.abs(ta - tb) <= atol)
    grazing = np.zeros_like(close)
    min_cos = None
    if rays is not None and mesh is not None and (~close).any():
        verts, tris = mesh
        far = np.flatnonzero(~close)
        idx = np.flatnonzero(both)[far]
        bound, cos = conditioning_bound(idx, a["prim"][idx], rays, verts, tris)
        ok = np.abs(ta[far] - tb[far]) <= bound
        grazing[far[ok]] = True
        close = close | grazing
        if ok.any():
            min_cos = float(cos[ok].min())
    tie = ~same & close
    real = ~same & ~close
    r = {
        "rays": n,
        "hits_a": int(hit_a.sum()),
        "hits_b": int(hit_b.sum()),
        # A file whose prim and t disagree about a miss (prim >= 0 with t = inf, or the reverse).
        "inconsistent_a": int(((a["prim"] >= 0) != np.isfinite(a["t"])).sum()),
        "inconsistent_b": int(((b["prim"] >= 0) != np.isfinite(b["t"])).sum()),
        "hit_a_miss_b": int((hit_a & ~hit_b).sum()),
        "miss_a_hit_b": int((~hit_a & hit_b).sum()),
        "common_hits": int(both.sum()),
        "prim_equal": int(same.sum()),
        "prim_ties": int(tie.sum()),
        "prim_real_mismatch": int(real.sum()),
        "max_rel_t": float(rel.max()) if rel.size else 0.0,
        "max_rel_t_same_prim": float(rel[same].max()) if same.any() else 0.0,
        "t_over_rtol": int((~close).sum()),
        "grazing": int(grazing.sum()),
        "grazing_min_cos": min_cos,
    }
    if r["prim_real_mismatch"]:
        idx = np.flatnonzero(both)[real][:5]
        r["first_real_mismatches"] = [
            (int(i), int(a["prim"][i]), float(a["t"][i]), int(b["prim"][i]), float(b["t"][i])) for i in idx
        ]
    for k in ("u", "v"):
        if k in a and k in b and same.any():
            r[f"max_abs_d{k}_same_prim"] = float(np.abs(a[k][both][same] - b[k][both][same]).max())
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rtol", type=float, default=1e-5, help="relative t tolerance (default 1e-5)")
    ap.add_argument("--atol", type=float, default=0.0,
                    help="absolute t tolerance, for hits at tiny t (default 0; run.sh passes 1e-6 of the mesh's diagonal over the rays' direction length)")
    ap.add_argument("--rays", help="the N x 6 or N x 8 float32 rays both files were cast with (for the conditioning bound)")
    ap.add_argument("--mesh", help="the OBJ mesh (for the conditioning bound)")
    ap.add_argument("--max-miss-disagree", type=int, default=0,
                    help="rays allowed to hit in one file and miss in the other (default 0)")
    ap.add_argument("--quiet", action="store_true", help="print one line only")
    args = ap.parse_args()

    a, b = load(args.a), load(args.b)
    if a["t"].shape != b["t"].shape:
        print(f"compare.py: {args.a} has {a['t'].shape[0]} rays, {args.b} has {b['t'].shape[0]}", file=sys.stderr)
        sys.exit(2)
    rays = mesh = None
    if (args.rays is None) != (args.mesh is None):
        print("compare.py: --rays and --mesh go together", file=sys.stderr)
        sys.exit(2)
    if args.rays is not None:
        try:
            rays = np.load(args.rays, allow_pickle=False)
        except (OSError, ValueError) as e:
            raise SystemExit(f"compare.py: cannot read {args.rays}: {e}")
        if rays.ndim != 2 or rays.shape[1] not in (6, 8) or rays.shape[0] != a["t"].shape[0]:
            print(f"compare.py: {args.rays}: shape {rays.shape}, expected {a['t'].shape[0]} x 6 or 8", file=sys.stderr)
            sys.exit(2)
        sys.path.insert(0, __import__("os").path.dirname(__file__))
        import meshio
        mesh = meshio.load_obj(args.mesh)[:2]
    r = compare(a, b, args.rtol, args.atol, rays, mesh)
    miss_dis = r["hit_a_miss_b"] + r["miss_a_hit_b"]
    ok = (miss_dis <= args.max_miss_disagree and r["prim_real_mismatch"] == 0 and r["t_over_rtol"] == 0
          and r["inconsistent_a"] == 0 and r["inconsistent_b"] == 0)
    verdict = "AGREE" if ok else "DISAGREE"
    summary = (f"{verdict}: {args.a} vs {args.b}: {r['rays']} rays, {r['common_hits']} hit in both, "
               f"{miss_dis} hit/miss disagreements, {r['prim_ties']} prim ties, "
               f"{r['prim_real_mismatch']} real prim mismatches, max rel t {r['max_rel_t']:.2e}")
    print(summary)
    if not args.quiet:
        print(f"  A: {args.a}: {r['hits_a']} hits" + (f", {r['inconsistent_a']} rays with prim/t disagreeing about a miss" if r["inconsistent_a"] else ""))
        print(f"  B: {args.b}: {r['hits_b']} hits" + (f", {r['inconsistent_b']} rays with prim/t disagreeing about a miss" if r["inconsistent_b"] else ""))
        print(f"  hit in A, miss in B: {r['hit_a_miss_b']}; miss in A, hit in B: {r['miss_a_hit_b']} (allowed: {args.max_miss_disagree})")
        print(f"  common hits: {r['common_hits']}; same prim: {r['prim_equal']}; ties (|dt| <= {args.rtol:g} rel): "
              f"{r['prim_ties']}; real mismatches: {r['prim_real_mismatch']}")
        print(f"  max rel t difference: {r['max_rel_t']:.3e} over common hits, {r['max_rel_t_same_prim']:.3e} "
              f"over same-prim hits; {r['t_over_rtol']} common hits over {args.rtol:g}"
              + (f" and the conditioning bound" if rays is not None else ""))
        if r["grazing"]:
            print(f"  grazing: {r['grazing']} hits over {args.rtol:g} but within the conditioning bound "
                  f"(smallest |cos theta| {r['grazing_min_cos']:.2e})")
        if "max_abs_du_same_prim" in r:
            print(f"  (info) max |du| {r['max_abs_du_same_prim']:.3e}, max |dv| {r.get('max_abs_dv_same_prim', 0):.3e} on same-prim hits")
        for i, pa, ta, pb, tb in r.get("first_real_mismatches", []):
            print(f"  ray {i}: A prim {pa} t {ta!r}, B prim {pb} t {tb!r}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
