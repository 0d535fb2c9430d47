"""Tabulates Mitsuba 3's BSDFs for skyport's parity tests.

For every case file `cases/NAME.xml` (one `<bsdf version="...">` element, either dialect) this
writes `crates/skyport-loaders/tests/fixtures/mitsuba-parity/NAME.tsv`: Mitsuba's `eval`
(f * |cos|) and `pdf` on a fixed grid of (viewer, light) direction pairs in the local shading
frame, and the directional albedo (the mean sample weight) for every viewer direction.

Run it through `run.sh`, which makes the virtual environment. Mitsuba is a benchmark and
parity peer only: nothing of the renderer depends on it.
"""

import math
import sys
from pathlib import Path

import drjit as dr
import mitsuba as mi
import numpy as np

HERE = Path(__file__).resolve().parent
CASES = HERE / "cases"
OUT = HERE.parent.parent / "crates" / "skyport-loaders" / "tests" / "fixtures" / "mitsuba-parity"

# Texture coordinates the BSDF is evaluated at (matters for textured cases only).
UV = (0.3, 0.6)
# Samples per viewer direction for the albedo (i.i.d., fixed seed).
ALBEDO_SAMPLES = 1 << 20


def direction(theta_deg, phi_deg):
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return (math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t))


# Viewer directions: front side at several elevations and azimuths, and two from behind
# (for two-sided and transmissive BSDFs; one-sided ones must be black there).
VIEWERS = [direction(t, p) for t, p in [(1, 10), (25, 40), (45, 200), (60, 300), (75, 95), (87, 170), (130, 20), (165, 250)]]
# Light directions: both hemispheres, away from exact mirror and refraction directions.
LIGHTS = [direction(t, p) for t in (3, 18, 33, 48, 63, 78, 102, 117, 132, 147, 162, 177) for p in (0, 65, 140, 215, 290)]


def interaction(wi_np):
    """A vectorised interaction in the identity shading frame with viewer directions `wi_np`."""
    n = wi_np.shape[0]
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(wi_np[:, 0], wi_np[:, 1], wi_np[:, 2])
    one, zero = dr.full(mi.Float, 1.0, n), dr.zeros(mi.Float, n)
    si.n = mi.Normal3f(zero, zero, one)
    si.sh_frame = mi.Frame3f(mi.Vector3f(one, zero, zero), mi.Vector3f(zero, one, zero), mi.Vector3f(zero, zero, one))
    si.dp_du = mi.Vector3f(one, zero, zero)
    si.dp_dv = mi.Vector3f(zero, one, zero)
    si.uv = mi.Point2f(dr.full(mi.Float, UV[0], n), dr.full(mi.Float, UV[1], n))
    si.t = dr.full(mi.Float, 1.0, n)
    return si


def tabulate(path):
    text = path.read_text()
    bsdf = mi.load_string(text)
    ctx = mi.BSDFContext()
    rows = []
    pairs = np.array([(v, l) for v in VIEWERS for l in LIGHTS], dtype=np.float64)
    si = interaction(pairs[:, 0, :])
    wo = mi.Vector3f(pairs[:, 1, 0], pairs[:, 1, 1], pairs[:, 1, 2])
    n = len(pairs)
    # A BSDF that is zero everywhere (delta only) returns literals: broadcast them.
    value = np.broadcast_to(np.array(bsdf.eval(ctx, si, wo)).reshape(3, -1), (3, n)).T
    pdf = np.broadcast_to(np.array(bsdf.pdf(ctx, si, wo)).reshape(-1), (n,))
    for (v, l), f, p in zip(pairs, value, pdf):
        rows.append("eval\t" + "\t".join(f"{x:.9g}" for x in (*v, *l, *f, p)))
    rng = np.random.default_rng(20261217)
    for v in VIEWERS:
        n = ALBEDO_SAMPLES
        si = interaction(np.tile(np.array(v), (n, 1)))
        u = rng.random((n, 3))
        _, weight = bsdf.sample(ctx, si, mi.Float(u[:, 0]), mi.Point2f(u[:, 1], u[:, 2]))
        w = np.broadcast_to(np.array(weight).reshape(3, -1), (3, n)).T
        w = np.where(np.isfinite(w), w, 0.0)
        mean, se = w.mean(axis=0), w.std(axis=0) / math.sqrt(n)
        rows.append("albedo\t" + "\t".join(f"{x:.9g}" for x in (*v, *mean, *se)))
    header = [
        f"# Mitsuba {mi.__version__} ({mi.variant()}) tabulation of tools/mitsuba-parity/cases/{path.name}",
        "# made by tools/mitsuba-parity/run.sh; do not edit",
        f"# uv\t{UV[0]}\t{UV[1]}",
        f"# albedo_samples\t{ALBEDO_SAMPLES}",
        "# eval rows: wo (viewer) xyz, wi (light) xyz, f*|cos| rgb, pdf",
        "# albedo rows: wo xyz, mean sample weight rgb, its standard error rgb",
    ]
    return "\n".join(header + rows) + "\n"


def main(names):
    mi.set_variant("llvm_ad_rgb")
    mi.file_resolver().prepend(str(CASES))
    OUT.mkdir(parents=True, exist_ok=True)
    paths = [CASES / f"{n}.xml" for n in names] if names else sorted(CASES.glob("*.xml"))
    for p in paths:
        if not p.is_file():
            sys.exit(f"no such case: {p}")
        (OUT / f"{p.stem}.tsv").write_text(tabulate(p))
        print(f"wrote {OUT / (p.stem + '.tsv')}")


if __name__ == "__main__":
    main(sys.argv[1:])
