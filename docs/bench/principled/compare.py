"""Mean over a principled sphere's pixels, skyport against Mitsuba 3 (see README.md).

usage: compare.py SPP NAME...   (run from this folder with Mitsuba 3.9.1's Python; renders
sphere-NAME.xml with Mitsuba's llvm_ad_rgb variant and with ../../../target/release/skyport)
"""
import subprocess
import sys

import mitsuba as mi
import numpy as np

mi.set_variant("llvm_ad_rgb")
SKYPORT = "../../../target/release/skyport"
W, FOV, DIST = 96, np.radians(30), np.hypot(0.5, 4.0)


def sphere_mask():
    """Pixels whose central ray is at least 1.5 pixels inside the sphere's silhouette."""
    t = np.tan(FOV / 2)
    ys, xs = np.mgrid[0:W, 0:W]
    x, y = ((xs + 0.5) / W * 2 - 1) * t, (1 - (ys + 0.5) / W * 2) * t
    return np.arctan(np.hypot(x, y)) < np.arcsin(1 / DIST) - 1.5 * 2 * t / W


def main(spp, names):
    mask = sphere_mask()
    for n in names:
        scene = mi.load_file(f"sphere-{n}.xml", spp=spp)
        theirs = np.array(mi.render(scene, seed=1))[:, :, :3]
        subprocess.run([SKYPORT, "render", f"sphere-{n}.xml", "--spp", str(spp), "--seed", "1",
                        "-o", f"/tmp/sphere-{n}.exr", "--quiet"], check=True)
        ours = np.array(mi.Bitmap(f"/tmp/sphere-{n}.exr"))[:, :, :3]
        ratio = ours[mask].mean(0) / theirs[mask].mean(0)
        print(f"{n}: {mask.sum()} pixels, mean ratio skyport / Mitsuba {ours[mask].mean() / theirs[mask].mean():.4f} (rgb {np.round(ratio, 4)})")


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2:])
