#!/usr/bin/env python3
"""Render a Mitsuba 3 scene file with Mitsuba and time it, beside `luxel render`.

    render_mitsuba.py SCENE.xml --variant llvm_ad_rgb --spp 1024 --pass-spp 256 -o out.exr [--repeat 3]

Prints one line per run and a summary: variant, spp, median seconds (of --repeat renders, after
one warm-up render that compiles Mitsuba's kernels), Msamples/s. With --pass-spp P the spp are
rendered as spp/P independent passes of P samples (different seeds) and averaged, which is how
Mitsuba's llvm variant renders high sample counts fastest. The image written is the average, in
linear float EXR.

The llvm variants need LLVM: on Debian `apt-get install libllvm19` and
`DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so` (set here when unset and present).
"""

import argparse
import os
import statistics
import sys
import time

LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--pass-spp", type=int, default=0, help="samples per pass (default: all in one)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="worker threads (default: all cores)")
    ap.add_argument("-o", "--output", default="")
    ap.add_argument("--no-warmup", action="store_true",
                    help="time the first render too (kernel compilation included), as a user running once sees it")
    a = ap.parse_args()
    if a.variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists(LLVM):
        os.environ["DRJIT_LIBLLVM_PATH"] = LLVM
    import mitsuba as mi
    import drjit as dr

    mi.set_variant(a.variant)
    if a.threads > 0:
        dr.set_thread_count(a.threads)
    t_load = time.perf_counter()
    scene = mi.load_file(a.scene)
    t_load = time.perf_counter() - t_load
    per = a.pass_spp if a.pass_spp > 0 else a.spp
    if a.spp % per != 0:
        sys.exit(f"render_mitsuba.py: --spp {a.spp} is not a multiple of --pass-spp {per}")
    passes = a.spp // per

    def render_all():
        acc = None
        for k in range(passes):
            img = mi.render(scene, spp=per, seed=k)
            acc = img if acc is None else acc + img
        out = acc / passes
        dr.eval(out)
        # dr.eval only launches the kernels (the LLVM backend runs them asynchronously): wait
        # for them, or the time would leave out the rendering itself.
        dr.sync_thread()
        return out

    if not a.no_warmup:
        render_all()  # warm-up: compiles the kernels
    times = []
    img = None
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        img = render_all()
        times.append(time.perf_counter() - t0)
        print(f"run {len(times)}: {times[-1]:.3f} s", file=sys.stderr)
    med = statistics.median(times)
    w, h = scene.sensors()[0].film().size()
    msps = w * h * a.spp / med / 1e6
    if a.output:
        mi.Bitmap(img).write(a.output)
    print(f"mitsuba {a.variant} spp {a.spp} ({passes} x {per}) median {med:.3f} s  {msps:.2f} Msamples/s"
          f"  (scene load {t_load:.3f} s)")


if __name__ == "__main__":
    main()
