"""Reference values of Mitsuba 3 (scalar_rgb) for luxel's materials.

Run from the workspace root with the Mitsuba 3.9.1 venv of benches/peers:

    benches/peers/.venv/bin/python crates/scene/tests/data/gen_mitsuba_bsdf.py

It writes crates/scene/tests/data/mitsuba_bsdf.txt, which crates/scene/tests/materials.rs
reads. Lines (whitespace-separated, '#' starts a comment):

    material ID key=value ...        a material, in Mitsuba's parameter names; colours r,g,b
    eval ID wi(3) wo(3) mitsuba_eval(3) correction(3) mitsuba_pdf pdf_correction
    delta ID wi(3) wo(3) mitsuba_weight(3)
    metal NAME eta(3) k(3)           Mitsuba's RGB eta and k of a named conductor

Directions are float32 values (written exactly, by their shortest repr), the same for both
renderers. `eval` is Mitsuba's BSDF times |cos theta_o| and `mitsuba_pdf` its density;
`delta` is the weight of a Dirac-delta sample (a smooth conductor, or plastic's specular
reflection with sample1 = 0).

The corrections are the known, deliberate differences, computed here independently of
both renderers' code: luxel evaluates Beckmann's Smith Lambda exactly (with erf), Mitsuba
with Walter's rational approximation, so for Beckmann correction = G1_exact(wi) G1_exact(wo)
/ (G1_mitsuba(wi) G1_mitsuba(wo)) and pdf_correction = G1_exact(wi) / G1_mitsuba(wi); luxel
computes plastic's internal diffuse Fresnel reflectance F_dr exactly (Walsh's closed form,
checked here against numerical integration), Mitsuba with a polynomial fit, so for plastic
correction = (1 - rho' F_dr_mitsuba) / (1 - rho' F_dr_exact) per channel, rho' = 1, or rho
with nonlinear. Everything else has correction 1.
"""

import math
import os
import sys

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mitsuba_bsdf.txt")


def f32(x):
    return float(np.float32(x))


def lit(x):
    """The shortest decimal that reads back as the same float32."""
    x = np.float32(x)
    if x != 0 and abs(x) < 1e-4:
        return np.format_float_scientific(x, unique=True, trim="0")
    return np.format_float_positional(x, unique=True, trim="0")


def vec(v):
    return " ".join(lit(c) for c in v)


def normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def as_f32_unit(v):
    v = normalize(v)
    return [f32(c) for c in v]


# --- Independent references for the corrections -------------------------------------------


def beckmann_g1_exact(v, m, au, av):
    v = np.asarray(v, dtype=np.float64)
    if np.dot(v, m) * v[2] <= 0:
        return 0.0
    xy = (au * v[0]) ** 2 + (av * v[1]) ** 2
    if xy == 0:
        return 1.0
    a = 1.0 / math.sqrt(xy / v[2] ** 2)
    lam = 0.5 * (math.erf(a) - 1.0) + math.exp(-a * a) / (2.0 * a * math.sqrt(math.pi))
    return 1.0 / (1.0 + lam)


def fresnel_dielectric(cos_i, eta):
    if cos_i < 0:
        eta, cos_i = 1.0 / eta, -cos_i
    s2 = 1.0 - cos_i * cos_i
    ct2 = 1.0 - s2 / (eta * eta)
    if ct2 <= 0:
        return 1.0
    ct = math.sqrt(ct2)
    rs = (cos_i - eta * ct) / (cos_i + eta * ct)
    rp = (eta * cos_i - ct) / (eta * cos_i + ct)
    return 0.5 * (rs * rs + rp * rp)


def fdr_exact(eta):
    """Cosine-weighted average of the Fresnel reflectance by Gauss-Legendre quadrature in
    mu^2 on many panels (independent of the closed form luxel uses)."""
    x, w = np.polynomial.legendre.leggauss(64)
    total = 0.0
    edges = np.concatenate([np.geomspace(1e-12, 1e-2, 40), np.linspace(1e-2, 1.0, 60)[1:]])
    edges = np.concatenate([[0.0], edges])
    for a, b in zip(edges[:-1], edges[1:]):
        t = 0.5 * (b - a) * x + 0.5 * (b + a)
        total += 0.5 * (b - a) * sum(wi * fresnel_dielectric(math.sqrt(ti), eta) for ti, wi in zip(t, w))
    return total


# --- Materials ----------------------------------------------------------------------------


def rgb(c):
    return {"type": "rgb", "value": list(c)}


MATERIALS = []


def material(mid, params, mitsuba_dict):
    MATERIALS.append((mid, params, mi.load_dict(mitsuba_dict)))


material(
    "rc_ggx_aniso_au",
    "type=roughconductor distribution=ggx alpha_u=0.15 alpha_v=0.4 material=Au",
    {"type": "roughconductor", "distribution": "ggx", "alpha_u": 0.15, "alpha_v": 0.4, "material": "Au"},
)
material(
    "rc_beckmann_aniso_rgb",
    "type=roughconductor distribution=beckmann alpha_u=0.35 alpha_v=0.1 eta=0.2,0.9,1.1 k=3.9,2.4,2.1",
    {"type": "roughconductor", "distribution": "beckmann", "alpha_u": 0.35, "alpha_v": 0.1,
     "eta": rgb([0.2, 0.9, 1.1]), "k": rgb([3.9, 2.4, 2.1])},
)
material(
    "rc_beckmann_iso_cr",
    "type=roughconductor distribution=beckmann alpha_u=0.6 alpha_v=0.6 material=Cr specular_reflectance=0.8,0.9,1",
    {"type": "roughconductor", "distribution": "beckmann", "alpha": 0.6, "material": "Cr",
     "specular_reflectance": rgb([0.8, 0.9, 1.0])},
)
material(
    "rd_ggx_aniso",
    "type=roughdielectric distribution=ggx alpha_u=0.2 alpha_v=0.45 int_ior=1.5 ext_ior=1",
    {"type": "roughdielectric", "distribution": "ggx", "alpha_u": 0.2, "alpha_v": 0.45,
     "int_ior": 1.5, "ext_ior": 1.0},
)
material(
    "rd_beckmann_iso",
    "type=roughdielectric distribution=beckmann alpha_u=0.3 alpha_v=0.3 int_ior=1.33 ext_ior=1.000277",
    {"type": "roughdielectric", "distribution": "beckmann", "alpha": 0.3,
     "int_ior": 1.33, "ext_ior": 1.000277},
)
material(
    "plastic_linear",
    "type=plastic diffuse_reflectance=0.8,0.3,0.1 int_ior=1.49 ext_ior=1.000277 nonlinear=false",
    {"type": "plastic", "diffuse_reflectance": rgb([0.8, 0.3, 0.1]), "int_ior": 1.49,
     "ext_ior": 1.000277, "nonlinear": False},
)
material(
    "plastic_nonlinear",
    "type=plastic diffuse_reflectance=0.2,0.6,0.9 specular_reflectance=0.7,0.7,0.7 int_ior=1.6 ext_ior=1 nonlinear=true",
    {"type": "plastic", "diffuse_reflectance": rgb([0.2, 0.6, 0.9]), "specular_reflectance": rgb([0.7, 0.7, 0.7]),
     "int_ior": 1.6, "ext_ior": 1.0, "nonlinear": True},
)
material("conductor_au", "type=conductor material=Au", {"type": "conductor", "material": "Au"})
material(
    "conductor_rgb",
    "type=conductor eta=1.5,0.5,2 k=0.5,4,1 specular_reflectance=0.9,1,0.8",
    {"type": "conductor", "eta": rgb([1.5, 0.5, 2.0]), "k": rgb([0.5, 4.0, 1.0]),
     "specular_reflectance": rgb([0.9, 1.0, 0.8])},
)

PARAMS = {mid: dict(kv.split("=") for kv in params.split()) for mid, params, _ in MATERIALS}


def floats(s):
    return [float(x) for x in s.split(",")]


# --- Direction pairs ----------------------------------------------------------------------

rng = np.random.RandomState(20240917)


def random_wi(below=False):
    cos = rng.uniform(0.08, 1.0)
    phi = rng.uniform(0, 2 * math.pi)
    s = math.sqrt(1 - cos * cos)
    z = -cos if below else cos
    return [s * math.cos(phi), s * math.sin(phi), z]


def facet(au, av):
    # A plausible facet normal: slopes of the order of the roughness.
    sx, sy = rng.normal(0, au), rng.normal(0, av)
    return normalize([-sx, -sy, 1.0])


def reflect(wi, m):
    wi = np.asarray(wi)
    return 2 * np.dot(wi, m) * m - wi


def refract(wi, m, eta_rel):
    """Refract wi about m (m on the outside); eta_rel = eta_inside / eta_outside."""
    wi = np.asarray(wi)
    c = np.dot(wi, m)
    eta_it = eta_rel if c > 0 else 1.0 / eta_rel
    eta_ti = 1.0 / eta_it
    ct2 = 1 - eta_ti * eta_ti * (1 - c * c)
    if ct2 <= 0:
        return None
    ct = math.sqrt(ct2) * (-1 if c > 0 else 1)
    return -eta_ti * wi + (eta_ti * c + ct) * m


def si_for(wi):
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(*wi)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Normal3f(0, 0, 1)
    return si


CTX = mi.BSDFContext()


def half_vector(wi, wo, p):
    wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
    if wi[2] * wo[2] > 0:
        m = normalize(wi + wo)
    else:
        eta = float(p["int_ior"]) / float(p["ext_ior"])
        eta = eta if wi[2] > 0 else 1.0 / eta
        m = normalize(wi + eta * wo)
    return m if m[2] >= 0 else -m


def corrections(mid, wi, wo):
    p = PARAMS[mid]
    if p.get("distribution") == "beckmann":
        au, av = float(p["alpha_u"]), float(p["alpha_v"])
        m = half_vector(wi, wo, p) if p["type"] == "roughdielectric" else normalize(np.add(wi, wo))
        d = mi.MicrofacetDistribution(mi.MicrofacetType.Beckmann, au, av)
        gm_i = float(d.smith_g1(mi.Vector3f(*wi), mi.Vector3f(*m)))
        gm_o = float(d.smith_g1(mi.Vector3f(*wo), mi.Vector3f(*m)))
        ge_i = beckmann_g1_exact(wi, m, au, av)
        ge_o = beckmann_g1_exact(wo, m, au, av)
        c = (ge_i * ge_o) / (gm_i * gm_o) if gm_i * gm_o > 0 else 1.0
        # Mitsuba's pdf uses G1 of wi turned above the surface.
        wi_up = np.asarray(wi) * (1 if wi[2] > 0 else -1)
        gm_up = float(d.smith_g1(mi.Vector3f(*wi_up), mi.Vector3f(*m)))
        ge_up = beckmann_g1_exact(wi_up, m, au, av)
        return [c, c, c], (ge_up / gm_up if gm_up > 0 else 1.0)
    if p["type"] == "plastic":
        eta = float(p["int_ior"]) / float(p["ext_ior"])
        f_m = float(mi.fresnel_diffuse_reflectance(1.0 / eta))
        f_e = fdr_exact(1.0 / eta)
        rho = floats(p["diffuse_reflectance"]) if p["nonlinear"] == "true" else [1.0, 1.0, 1.0]
        return [(1 - r * f_m) / (1 - r * f_e) for r in rho], 1.0
    return [1.0, 1.0, 1.0], 1.0


def pairs_for(mid, n=20):
    p = PARAMS[mid]
    out = []
    kind = p["type"]
    while len(out) < n:
        if kind == "plastic":
            wi, wo = random_wi(), random_wi()
        elif kind == "roughconductor":
            au, av = float(p["alpha_u"]), float(p["alpha_v"])
            wi = random_wi()
            wo = reflect(wi, facet(au, av))
            if wo[2] <= 0.02:
                continue
        else:
            au, av = float(p["alpha_u"]), float(p["alpha_v"])
            eta = float(p["int_ior"]) / float(p["ext_ior"])
            below = len(out) % 2 == 1
            wi = random_wi(below)
            m = facet(au, av)
            if len(out) % 4 < 2:
                wo = reflect(wi, m)
                if wo[2] * wi[2] <= 0 or abs(wo[2]) < 0.02:
                    continue
            else:
                wo = refract(wi, m, eta)
                if wo is None or wo[2] * wi[2] >= 0 or abs(wo[2]) < 0.02:
                    continue
        out.append((as_f32_unit(wi), as_f32_unit(wo)))
    return out


def main():
    lines = [
        "# Mitsuba 3 (%s, scalar_rgb) reference values for luxel's materials." % mi.__version__,
        "# Generated by: benches/peers/.venv/bin/python crates/scene/tests/data/gen_mitsuba_bsdf.py",
        "# Format and corrections: see the script's docstring.",
    ]
    for mid, params, _ in MATERIALS:
        lines.append("material %s %s" % (mid, params))
    for mid, params, bsdf in MATERIALS:
        kind = PARAMS[mid]["type"]
        if kind == "conductor":
            for _ in range(8):
                wi = as_f32_unit(random_wi())
                bs, w = bsdf.sample(CTX, si_for(wi), 0.5, mi.Point2f(0.5, 0.5))
                wo = [float(bs.wo[i]) for i in range(3)]
                lines.append("delta %s %s %s %s" % (mid, vec(wi), vec(wo), vec([float(w[i]) for i in range(3)])))
            continue
        for wi, wo in pairs_for(mid):
            si = si_for(wi)
            v = bsdf.eval(CTX, si, mi.Vector3f(*wo))
            pdf = float(bsdf.pdf(CTX, si, mi.Vector3f(*wo)))
            corr, pcorr = corrections(mid, wi, wo)
            lines.append(
                "eval %s %s %s %s %s %s %s"
                % (mid, vec(wi), vec(wo), " ".join(repr(float(v[i])) for i in range(3)),
                   " ".join(repr(float(c)) for c in corr), repr(pdf), repr(float(pcorr)))
            )
        if kind == "plastic":
            for _ in range(4):
                wi = as_f32_unit(random_wi())
                bs, w = bsdf.sample(CTX, si_for(wi), 0.0, mi.Point2f(0.5, 0.5))
                wo = [float(bs.wo[i]) for i in range(3)]
                lines.append("delta %s %s %s %s" % (mid, vec(wi), vec(wo), vec([float(w[i]) for i in range(3)])))
    ior = os.path.join(os.path.dirname(mi.__file__), "data", "ior")
    names = sorted({f[:-8] for f in os.listdir(ior) if f.endswith(".eta.spd")}
                   & {f[:-6] for f in os.listdir(ior) if f.endswith(".k.spd")})
    for name in names:
        p = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
        eta, k = p["eta.value"], p["k.value"]
        lines.append("metal %s %s %s" % (name, vec([eta[i] for i in range(3)]), vec([k[i] for i in range(3)])))
    with open(OUT, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote %d lines to %s" % (len(lines), OUT), file=sys.stderr)


if __name__ == "__main__":
    main()
