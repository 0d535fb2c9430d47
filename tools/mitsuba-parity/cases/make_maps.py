"""Writes the tiny maps of the normalmap / bumpmap parity cases (run once; the EXR files are
committed): `normalmap-4x4.exr`, a tangent-space normal map whose 16 texels tilt in
different directions (encoded as (n + 1) / 2), and `height-4x4.exr`, a grey height field.
Run with the Mitsuba virtual environment's python (it has numpy and Mitsuba's EXR writer)."""

from pathlib import Path

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = Path(__file__).resolve().parent
rng = np.random.default_rng(14)

# Normals within 40 degrees of +z, azimuths all round.
theta = np.radians(rng.uniform(0.0, 40.0, (4, 4)))
phi = rng.uniform(0.0, 2.0 * np.pi, (4, 4))
n = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
mi.Bitmap(((n + 1.0) / 2.0).astype(np.float32)).write(str(HERE / "normalmap-4x4.exr"))

height = rng.uniform(0.0, 1.0, (4, 4))
mi.Bitmap(np.repeat(height[:, :, None], 3, axis=2).astype(np.float32)).write(str(HERE / "height-4x4.exr"))
print("wrote", HERE / "normalmap-4x4.exr", HERE / "height-4x4.exr")
