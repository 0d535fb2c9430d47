"""Renders a scene file with Mitsuba 3 (llvm_ad_rgb, 2 threads) to an EXR, for render-level parity.

Usage: render.py SCENE.xml OUT.exr [--spp N] [--seed S] [-D name=value ...]

Prints the render's CPU seconds (loading and JIT warm-up excluded: one untimed 1-spp render
first). Run it through `render.sh`, which makes the virtual environment.
"""

import argparse
import resource
import time

import drjit as dr
import mitsuba as mi


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("-D", action="append", default=[], help="scene parameter name=value")
    a = ap.parse_args()
    mi.set_variant("llvm_ad_rgb")
    dr.set_thread_count(a.threads)
    params = dict(kv.split("=", 1) for kv in a.D)
    scene = mi.load_file(a.scene, **params)
    dr.eval(mi.render(scene, spp=1, seed=a.seed + 1_000_000))
    dr.sync_thread()
    c0, t0 = cpu_seconds(), time.time()
    img = mi.render(scene, spp=a.spp, seed=a.seed)
    dr.eval(img)
    dr.sync_thread()
    c1, t1 = cpu_seconds(), time.time()
    mi.Bitmap(img).write(a.out)
    print(f"mitsuba {mi.__version__} {a.scene}: {a.spp} spp, {c1 - c0:.2f} CPU s, {t1 - t0:.2f} s wall -> {a.out}")


if __name__ == "__main__":
    main()
