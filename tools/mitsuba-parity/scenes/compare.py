"""Renders a scene of this folder with Mitsuba 3 and compares it with skyport's EXR.

    python compare.py SCENE OURS.exr [SPP]

Prints both means over the central disc of radius 20 px (inside the sphere's or the
rectangle's image; 64x64 films), per channel, and their ratio (ours / Mitsuba), with the
standard error of Mitsuba's mean estimated from 4 independent renders.
"""

import sys
from pathlib import Path

import mitsuba as mi
import numpy as np

mi.set_variant("llvm_ad_rgb")


def region_mean(img):
    h, w = img.shape[:2]
    y, x = np.mgrid[0:h, 0:w]
    disc = (x + 0.5 - w / 2) ** 2 + (y + 0.5 - h / 2) ** 2 < 20.0 ** 2
    return img[disc][:, :3].mean(axis=0)


def main(scene, ours, spp=256):
    s = mi.load_file(str(Path(__file__).resolve().parent / f"{scene}.xml"))
    means = [region_mean(np.array(mi.render(s, spp=spp // 4, seed=k))) for k in range(4)]
    theirs = np.mean(means, axis=0)
    se = np.std(means, axis=0, ddof=1) / 2.0
    mine = region_mean(np.array(mi.Bitmap(ours)))
    print(f"{scene}: Mitsuba {np.round(theirs, 4)} (se {np.round(se, 4)}), ours {np.round(mine, 4)}, ratio {np.round(mine / theirs, 4)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(int(a) for a in sys.argv[3:]))
