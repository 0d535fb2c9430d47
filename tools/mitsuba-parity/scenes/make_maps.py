"""Writes the maps of plane-maps.xml: `bumps-height-64.exr`, a smooth height field of sines
(values in [0, 1]), and `bumps-normal-64.exr`, the tangent-space normal map of the same field
(encoded as (n + 1) / 2, Mitsuba's image convention: row 0 at v = 0). Run with the Mitsuba
virtual environment's python."""

from pathlib import Path

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = Path(__file__).resolve().parent
N = 64
u = (np.arange(N) + 0.5) / N
uu, vv = np.meshgrid(u, u)  # rows: Mitsuba's v (down the image)
k = 2.0 * np.pi * 3.0
h = 0.5 + 0.25 * np.sin(k * uu) * np.cos(k * vv) + 0.25 * np.sin(2.0 * k * vv + 1.0) * 0.5
mi.Bitmap(np.repeat(h[:, :, None], 3, axis=2).astype(np.float32)).write(str(HERE / "bumps-height-64.exr"))
# Normals of z = 0.06 h(u, v) over the unit square, in the frame (dp_du, dp_dv, n) of
# Mitsuba's rectangle.
dh_du = 0.06 * 0.25 * k * np.cos(k * uu) * np.cos(k * vv)
dh_dv = 0.06 * (-0.25 * k * np.sin(k * uu) * np.sin(k * vv) + 0.25 * k * np.cos(2.0 * k * vv + 1.0))
n = np.stack([-dh_du, -dh_dv, np.ones_like(h)], axis=-1)
n /= np.linalg.norm(n, axis=-1, keepdims=True)
mi.Bitmap(((n + 1.0) / 2.0).astype(np.float32)).write(str(HERE / "bumps-normal-64.exr"))
print("max tilt (deg)", np.degrees(np.arccos(n[..., 2].min())))
