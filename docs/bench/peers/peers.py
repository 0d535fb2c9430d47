"""Peer benchmark: skyport against Mitsuba 3 on the same scene files (see README.md).

Run it through run.sh, which makes the virtual environment with Mitsuba 3 and finds skyport:
    run.sh [sponza] [livingroom] [livingroom-sun]      (no names: all three)

Per scene, back to back: a converged Mitsuba 3 reference (rendered once, cached under
target/peers/refs/), then Mitsuba 3, then each skyport configuration, all at the same spp on 2
threads. Mitsuba renders through tools/mitsuba-parity/render.py (CPU seconds of the render only,
after an untimed 1-spp warm-up for the JIT); skyport's CPU seconds are those of its
`rendered in X s (Y CPU s)` line. Every image is measured with `skyport compare IMAGE REF`.

Environment (all optional):
  QUICK=1              smoke test: 80x45, 4 spp, 16-spp references; results under target/peers/quick/
  PEERS_WIDTH/HEIGHT   resolution of every selected scene (both or neither)
  PEERS_SPP            spp of the measured renders
  PEERS_REF_SPP        spp of the references
  PEERS_REF_CHUNK_SPP  spp per reference render (default: about 2^25 samples a chunk, so that
                       Mitsuba's wavefront stays small; chunks are averaged)
  PEERS_THREADS        threads of both renderers (default 2)
  PEERS_WORK           images and references (default <repo>/target/peers)
  PEERS_TABLE_DIR      where table.md / table.csv go (default: docs/bench/peers for a run with
                       the default settings, else the run's folder under PEERS_WORK)
  SKYPORT_SHARED       the shared folder with scenes/ (default <repo>/../shared)
  SKYPORT              the skyport binary (run.sh: <repo>/target/release/skyport)
"""

import csv
import datetime
import os
import platform
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
RENDER_PY = ROOT / "tools" / "mitsuba-parity" / "render.py"

# name -> folder under scenes/, the file Mitsuba renders, the skyport rows, size, spp, reference spp.
# A skyport row is (label, scene file, extra options); the label names the strategy asked for,
# the table also shows the strategy skyport reports.
SCENES = {
    "sponza": dict(
        folder="sponza",
        mitsuba="scene.xml",
        skyport=[
            ("dome", "scene.xml", ["--dome-sampling", "dome"]),
            ("default (auto)", "scene.xml", []),
            ("default (auto), portals", "scene-with-portals.xml", []),
        ],
        size=(640, 360),
        spp=32,
        ref_spp=1024,
    ),
    "livingroom": dict(
        folder="living-room",
        mitsuba="scene-320x180.xml",
        skyport=[
            ("default", "scene-320x180.xml", []),
            ("default (auto), portals", "scene-with-portals.xml", []),
        ],
        size=(320, 180),
        spp=64,
        ref_spp=2048,
    ),
    "livingroom-sun": dict(
        folder="living-room",
        mitsuba="scene-sun-320x180.xml",
        skyport=[
            ("default", "scene-sun-320x180.xml", []),
            ("default (auto), portals", "scene-sun-with-portals.xml", []),
        ],
        size=(320, 180),
        spp=64,
        ref_spp=2048,
        # Under this sun Mitsuba's 2048-spp reference is not converged where sunlight comes
        # through the plant's masked leaves (README.md): a skyport reference as well.
        skyport_ref=("scene-sun-320x180.xml", [], 2048),
    ),
}


def env_int(name):
    v = os.environ.get(name, "").strip()
    return int(v) if v else None


def run(cmd, log):
    """Runs cmd, appends its command line and output to log, returns stdout + stderr."""
    print("  $ " + " ".join(str(c) for c in cmd), flush=True)
    p = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(log, "a") as f:
        f.write("$ " + " ".join(str(c) for c in cmd) + "\n" + p.stdout + "\n")
    if p.returncode != 0:
        sys.exit(f"failed (exit status {p.returncode}): {' '.join(str(c) for c in cmd)}\n{p.stdout}")
    return p.stdout


def grab(pattern, text, what):
    m = re.search(pattern, text)
    if not m:
        sys.exit(f"cannot find {what} in:\n{text}")
    return m


def film_size_params(scene):
    """Mitsuba's view of the film: {'width': value, 'height': value} as written (a number or $name)."""
    film = ET.parse(scene).getroot().find(".//sensor/film")
    out = {}
    for e in film if film is not None else []:
        if e.tag == "integer" and e.get("name") in ("width", "height"):
            out[e.get("name")] = e.get("value")
    return out


def mitsuba_scene_at(scene, size, work):
    """The file and -D parameters that make Mitsuba render `scene` at `size`.

    Films sized by a <default> ($resx) get -D; a film with literal numbers that differ from
    `size` gets a rewritten copy under work/tmp/ (film size changed, every file path made
    absolute, nothing else touched), since render.py has no resolution option."""
    film = film_size_params(scene)
    want = {"width": str(size[0]), "height": str(size[1])}
    if set(film) != {"width", "height"}:
        sys.exit(f"{scene}: no film width/height found")
    params, literal_ok = [], True
    for k in ("width", "height"):
        v = film[k]
        if v.startswith("$"):
            params += ["-D", f"{v[1:]}={want[k]}"]
        elif v != want[k]:
            literal_ok = False
    if literal_ok:
        return scene, params
    if params:
        sys.exit(f"{scene}: film mixes $parameters and numbers; not supported")
    tree = ET.parse(scene)
    base = scene.parent
    for e in tree.getroot().iter():
        if e.tag == "string" and e.get("name") == "filename":
            e.set("value", str((base / e.get("value")).resolve()))
        if e.tag == "include" and e.get("filename"):
            e.set("filename", str((base / e.get("filename")).resolve()))
    for e in tree.getroot().find(".//sensor/film"):
        if e.tag == "integer" and e.get("name") in want:
            e.set("value", want[e.get("name")])
    out = work / "tmp" / f"{scene.parent.name}-{scene.stem}-{size[0]}x{size[1]}.xml"
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out, []


def mitsuba_render(scene, out, spp, seed, threads, params, log):
    text = run([sys.executable, RENDER_PY, scene, out, "--spp", spp, "--seed", seed, "--threads", threads, *params], log)
    m = grab(r"(\d+) spp, ([\d.]+) CPU s, ([\d.]+) s wall", text, "Mitsuba's CPU seconds")
    return dict(cpu=float(m.group(2)), wall=float(m.group(3)), setup_cpu=None, reported="", notes="")


def skyport_render(skyport, scene, out, size, spp, seed, threads, extra, log):
    cmd = [skyport, "render", scene, "--width", size[0], "--height", size[1], "--spp", spp, "--seed", seed,
           "--threads", threads, "--quiet", *extra, "-o", out]
    text = run(cmd, log)
    m = grab(r"rendered in ([\d.]+) s \(([\d.]+) CPU s\)", text, "skyport's summary line")
    strategy = grab(r"\d+ spp, dome sampling ([\w-]+)", text, "skyport's strategy").group(1)
    setup = re.search(r"set up in [\d.]+ s, ([\d.]+) CPU s", text)
    mixture = re.search(r"auto mixture: ([^(]*?)\s*\(", text)
    if mixture:
        strategy += f": {mixture.group(1)}"
    notes = ""
    if "non-finite samples dropped" in text:
        notes += (", " if notes else "") + grab(r"(\d+) non-finite samples dropped", text, "").group(0)
    return dict(cpu=float(m.group(2)), wall=float(m.group(1)), setup_cpu=float(setup.group(1)) if setup else None,
                reported=strategy, notes=notes)


def cpu_with_setup(result):
    """CPU seconds of the render plus skyport's dome-sampling setup (pilot, search, training)."""
    return result["cpu"] + (result["setup_cpu"] or 0.0)


def compare(skyport, image, ref, log):
    text = run([skyport, "compare", image, ref], log)
    get = lambda k: float(grab(rf"(?m)^{k}\s+(\S+)", text, k).group(1))
    return dict(mse=get("MSE"), relmse=get("relMSE"), mean_ratio=get("mean ratio"),
                nonfinite=int(get("non-finite")))


def reference(name, cfg, scene, params, size, ref_spp, chunk_spp, threads, work, log):
    """The cached Mitsuba reference: ref_spp samples in chunks of chunk_spp (seeds 1000, 1001, ...;
    the measured renders use seed 0), averaged weighted by spp. Finished chunks survive an
    interrupted run."""
    import numpy as np
    import mitsuba as mi

    key = f"{name}-{Path(cfg['mitsuba']).stem}-{size[0]}x{size[1]}-{ref_spp}spp"
    out = work / "refs" / f"{key}.exr"
    if out.exists():
        print(f"  reference {out} (cached)")
        return out, None
    chunks_dir = work / "refs" / f"{key}.chunks"
    chunks_dir.mkdir(parents=True, exist_ok=True)
    total, done, acc, cpu = ref_spp, 0, None, 0.0
    i = 0
    while done < total:
        n = min(chunk_spp, total - done)
        chunk = chunks_dir / f"chunk{i:03d}-seed{1000 + i}-{n}spp.exr"
        if not chunk.exists():
            tmp = chunk.with_name("partial-" + chunk.name)
            cpu += mitsuba_render(scene, tmp, n, 1000 + i, threads, params, log)["cpu"]
            tmp.rename(chunk)
        img = np.array(mi.Bitmap(str(chunk)), dtype=np.float64)
        acc = img * n if acc is None else acc + img * n
        done += n
        i += 1
    tmp = out.with_name("partial-" + out.name)
    mi.Bitmap((acc / total).astype(np.float32)).write(str(tmp))
    tmp.rename(out)
    for c in chunks_dir.iterdir():
        c.unlink()
    chunks_dir.rmdir()
    print(f"  reference {out}: {total} spp in {i} chunks, {cpu:.1f} CPU s (chunks rendered this run)")
    return out, cpu


def skyport_reference(name, cfg, folder, size, threads, skyport, work, log):
    """The cached skyport reference of cfg['skyport_ref'] = (file, options, spp), seed 1000."""
    file, extra, spp = cfg["skyport_ref"]
    out = work / "refs" / f"{name}-skyport-{Path(file).stem}-{size[0]}x{size[1]}-{spp}spp.exr"
    if out.exists():
        print(f"  skyport reference {out} (cached)")
        return out, spp, None
    tmp = out.with_name("partial-" + out.name)
    r = skyport_render(skyport, folder / file, tmp, size, spp, 1000, threads, extra, log)
    tmp.rename(out)
    print(f"  skyport reference {out}: {spp} spp, {r['cpu']:.1f} CPU s")
    return out, spp, r["cpu"]


def fmt(x, f):
    return "" if x is None else format(x, f)


def main():
    names = sys.argv[1:] or list(SCENES)
    for n in names:
        if n not in SCENES:
            sys.exit(f"unknown scene {n!r}; known: {', '.join(SCENES)}")
    quick = os.environ.get("QUICK", "") not in ("", "0")
    w, h = env_int("PEERS_WIDTH"), env_int("PEERS_HEIGHT")
    if (w is None) != (h is None):
        sys.exit("give both PEERS_WIDTH and PEERS_HEIGHT")
    if quick and w is None:
        w, h = 80, 45
    spp_o = env_int("PEERS_SPP") or (4 if quick else None)
    ref_o = env_int("PEERS_REF_SPP") or (16 if quick else None)
    chunk_o = env_int("PEERS_REF_CHUNK_SPP")
    threads = env_int("PEERS_THREADS") or 2
    default_run = not quick and w is None and spp_o is None and ref_o is None and threads == 2
    work = Path(os.environ.get("PEERS_WORK") or ROOT / "target" / "peers").resolve()
    run_dir = work / ("full" if default_run else "quick" if quick else "custom")
    table_dir = Path(os.environ.get("PEERS_TABLE_DIR") or (HERE if default_run else run_dir)).resolve()
    shared = Path(os.environ.get("SKYPORT_SHARED") or ROOT.parent / "shared").resolve()
    skyport = Path(os.environ.get("SKYPORT") or ROOT / "target" / "release" / "skyport")
    (run_dir / "images").mkdir(parents=True, exist_ok=True)
    table_dir.mkdir(parents=True, exist_ok=True)
    log = run_dir / "log.txt"
    log.write_text("")

    import mitsuba as mi
    import drjit as dr

    cpu_model = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    git = lambda *a: subprocess.run(["git", "-C", ROOT, *a], capture_output=True, text=True).stdout.strip()
    rev = git("describe", "--always", "--dirty", "--abbrev=10")
    sky_version = subprocess.run([skyport, "--version"], capture_output=True, text=True).stdout.strip()
    started = datetime.datetime.now().astimezone()
    load_start = os.getloadavg()

    rows, refs, sky_refs = [], [], []
    for name in names:
        cfg = SCENES[name]
        size = (w, h) if w else cfg["size"]
        spp = spp_o or cfg["spp"]
        ref_spp = ref_o or cfg["ref_spp"]
        chunk_spp = chunk_o or 1 << max(0, (2**25 // (size[0] * size[1])).bit_length() - 1)
        folder = shared / "scenes" / cfg["folder"]
        print(f"{name}: {size[0]}x{size[1]}, {spp} spp, reference {ref_spp} spp", flush=True)
        m_scene, m_params = mitsuba_scene_at(folder / cfg["mitsuba"], size, work)
        m_notes = "" if m_scene == folder / cfg["mitsuba"] else \
            f"Mitsuba rendered {m_scene.relative_to(work)} (the file with its film set to {size[0]}x{size[1]} and absolute paths)"
        ref, ref_cpu = reference(name, cfg, m_scene, m_params, size, ref_spp, min(chunk_spp, ref_spp), threads, work, log)
        refs.append((name, cfg, ref, ref_spp, ref_cpu))
        sky_ref = skyport_reference(name, cfg, folder, size, threads, skyport, work, log) if "skyport_ref" in cfg else None
        if sky_ref:
            sky_refs.append((name, *sky_ref))
        pixels = size[0] * size[1]

        def add(renderer, label, file, result, image):
            result.update(compare(skyport, image, ref, log))
            if sky_ref:
                result["relmse_skyref"] = compare(skyport, image, sky_ref[0], log)["relmse"]
            rows.append(dict(scene=name, file=f"{cfg['folder']}/{file}", renderer=renderer, strategy=label,
                             reported=result["reported"], width=size[0], height=size[1], spp=spp, cpu_s=result["cpu"],
                             wall_s=result["wall"], setup_cpu_s=result["setup_cpu"],
                             samples_per_cpu_s=pixels * spp / result["cpu"], relmse=result["relmse"],
                             mse=result["mse"], mean_ratio=result["mean_ratio"], nonfinite=result["nonfinite"],
                             ttuv=result["relmse"] * cpu_with_setup(result), ref_spp=ref_spp, notes=result["notes"],
                             relmse_skyref=result.get("relmse_skyref"),
                             ttuv_skyref=result["relmse_skyref"] * cpu_with_setup(result) if sky_ref else None))

        img = run_dir / "images" / f"{name}-mitsuba.exr"
        add("Mitsuba 3", "path (NEE + MIS)", cfg["mitsuba"],
            dict(mitsuba_render(m_scene, img, spp, 0, threads, m_params, log), notes=m_notes), img)
        mitsuba_row = rows[-1]
        for k, (label, file, extra) in enumerate(cfg["skyport"]):
            img = run_dir / "images" / f"{name}-skyport-{k}.exr"
            add("skyport", label, file, skyport_render(skyport, folder / file, img, size, spp, 0, threads, extra, log), img)
        for r in rows:
            if r["scene"] == name:
                r["speed_vs_mitsuba"] = r["samples_per_cpu_s"] / mitsuba_row["samples_per_cpu_s"]
                r["ttuv_vs_mitsuba"] = r["ttuv"] / mitsuba_row["ttuv"] if mitsuba_row["ttuv"] > 0 else None
                if r.get("ttuv_skyref") is not None and mitsuba_row.get("ttuv_skyref"):
                    r["ttuv_skyref_vs_mitsuba"] = r["ttuv_skyref"] / mitsuba_row["ttuv_skyref"]
        for r in rows[-1 - len(cfg["skyport"]):]:
            print(f"  {r['renderer']:9} {r['strategy']:24} {r['cpu_s']:8.2f} CPU s  {r['samples_per_cpu_s']:.3e} samples/CPU-s"
                  f"  relMSE {r['relmse']:.3e}  TTUV {r['ttuv']:.3e}", flush=True)

    load_end = os.getloadavg()
    fields = ["scene", "file", "renderer", "strategy", "reported", "width", "height", "spp", "cpu_s", "wall_s",
              "setup_cpu_s", "samples_per_cpu_s", "speed_vs_mitsuba", "mse", "relmse", "mean_ratio", "nonfinite",
              "ttuv", "ttuv_vs_mitsuba", "ref_spp", "relmse_skyref", "ttuv_skyref", "ttuv_skyref_vs_mitsuba", "notes"]
    with open(table_dir / "table.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=fields)
        wr.writeheader()
        for r in rows:
            wr.writerow({k: ("" if r.get(k) is None else r[k]) for k in fields})

    mode = "default settings" if default_run else "QUICK smoke test (not the benchmark)" if quick else "custom settings (not the default benchmark)"
    md = [
        "# Peer benchmark: skyport vs Mitsuba 3",
        "",
        f"Made by `docs/bench/peers/run.sh {' '.join(sys.argv[1:])}` ({mode}); see [README.md](README.md) for what is "
        "measured and the caveats.",
        "",
        f"- machine: `{cpu_model}`, {os.cpu_count()} cores, {platform.system()} {platform.release()}; "
        f"load average {load_start[0]:.2f} at the start, {load_end[0]:.2f} at the end",
        f"- date: {started:%Y-%m-%d %H:%M %Z}",
        f"- Mitsuba {mi.__version__} (Dr.Jit {dr.__version__}), variant `llvm_ad_rgb`, {threads} threads",
        f"- skyport: `{sky_version}`, git `{rev}` (binary `{skyport}`), {threads} threads",
        "- references: Mitsuba 3 at high spp (seeds 1000+, the renders use seed 0): "
        + "; ".join(f"{n} {s} spp" + (f" ({c:.1f} CPU s)" if c is not None else " (cached)") for n, _, _, s, c in refs)
        + "".join(f"; and for {n} a skyport reference, {s} spp (seed 1000)" for n, _, s, _ in sky_refs),
        "",
        "CPU s: the render only (loading, BVH building, Mitsuba's JIT warm-up and skyport's dome-sampling setup "
        "excluded; the setup is its own column). samples/CPU-s = width x height x spp / CPU s. "
        "TTUV (time to unit variance) = relMSE x (CPU s + setup CPU s), lower is better. Ratios are this row over "
        "the scene's Mitsuba row: samples/CPU-s higher = faster, TTUV lower = less noise per CPU second.",
        "",
        "| scene | file | renderer | strategy (reported) | size | spp | CPU s | setup CPU s | samples/CPU-s | "
        "samples/CPU-s ours/Mitsuba | relMSE | mean ratio | TTUV | TTUV ours/Mitsuba | "
        "relMSE vs skyport ref | TTUV ours/Mitsuba vs skyport ref |",
        "|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        strategy = r["strategy"] if r["renderer"] != "skyport" else f"{r['strategy']} ({r['reported']})"
        md.append(
            f"| {r['scene']} | `{r['file']}` | {r['renderer']} | {strategy} | {r['width']}x{r['height']} | {r['spp']} | "
            f"{r['cpu_s']:.2f} | {fmt(r['setup_cpu_s'], '.2f')} | {r['samples_per_cpu_s']:.3e} | "
            f"{r['speed_vs_mitsuba']:.2f} | {r['relmse']:.3e} | {r['mean_ratio']:.4f} | {r['ttuv']:.3e} | "
            f"{fmt(r['ttuv_vs_mitsuba'], '.2f')} | {fmt(r.get('relmse_skyref'), '.3e')} | "
            f"{fmt(r.get('ttuv_skyref_vs_mitsuba'), '.2f')} |"
        )
    notes = [f"- {r['scene']}, {r['strategy']}: {r['notes']}" for r in rows if r["notes"]]
    nonfinite = [f"- {r['scene']}, {r['renderer']} {r['strategy']}: {r['nonfinite']} non-finite pixels" for r in rows if r["nonfinite"]]
    if notes or nonfinite:
        md += ["", "Notes:", ""] + notes + nonfinite
    md.append("")
    (table_dir / "table.md").write_text("\n".join(md))
    print(f"wrote {table_dir / 'table.md'} and table.csv; images under {run_dir / 'images'}; log {log}")


if __name__ == "__main__":
    main()
