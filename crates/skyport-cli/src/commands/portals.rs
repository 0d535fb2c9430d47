//! `skyport portals`: finds the openings through which the sky lights what the camera sees
//! and writes portals for them (Mitsuba 3 or pbrt-v4 syntax), with a table of what each
//! carries and what no portal covers ([`skyport::openings`]).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use skyport::openings::{find_portals, Coverage, EscapeOptions, DEFAULT_PATHS, DEFAULT_SEED};
use skyport::glam::Vec3;
use skyport_loaders::write::{mitsuba_portals, pbrt_portals, NamedPortal};

use crate::args::scene::SceneArgs;

/// The syntax of the written portals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PortalFormat {
    /// Mitsuba 3 `<emitter type="portal">` blocks: a scene file to `<include>`.
    Mitsuba,
    /// pbrt-v4 `"point3 portal"` lists, one per `LightSource "infinite"`.
    Pbrt,
}

/// Options of `skyport portals`.
#[derive(Args)]
pub struct PortalsArgs {
    /// The scene and what to change in it.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Write the portals to FILE (default: print them to standard output).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Syntax of the portals (default: pbrt for a .pbrt output file, else mitsuba).
    #[arg(long)]
    pub format: Option<PortalFormat>,
    /// Camera paths per pixel (default: 32768 paths in all, spread over the image).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Seed of the camera paths (the same seed gives the same portals).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Worker threads (default: all cores; the result does not depend on it).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Runs `skyport portals`.
pub fn run(args: PortalsArgs) -> Result<()> {
    let scene = args.scene.build()?;
    let (_, _, w, h) = scene.settings.film.region();
    let paths = match args.spp {
        Some(spp) => u32::try_from(u64::from(w) * u64::from(h) * u64::from(spp.max(1))).unwrap_or(u32::MAX),
        None => DEFAULT_PATHS,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().context("starting worker threads")?;
    let start = Instant::now();
    let cpu = skyport::cpu_time::process_cpu_time();
    let found = pool.install(|| find_portals(&scene, &EscapeOptions { paths, seed: args.seed }))?;
    let cpu = skyport::cpu_time::cpu_time_since(cpu).map_or(String::new(), |c| format!(", {:.2} CPU s", c.as_secs_f64()));
    let source = scene.settings.source.display().to_string();
    eprintln!(
        "{source}: {} camera paths, {} escapes ({} located on the enclosure), {} rays in {:.2} s{cpu}; building axes {}",
        found.paths,
        found.coverage.escapes,
        found.located,
        found.rays,
        start.elapsed().as_secs_f64(),
        found.axes.map(|a| format!("({:.3}, {:.3}, {:.3})", a.x, a.y, a.z)).join(" ")
    );
    if found.placement.outdoors {
        eprintln!(
            "only {:.1}% of the sky light reaching the camera leaves from inside an enclosure: the scene is outdoors, portals do not apply; none written",
            100.0 * found.placement.enclosed_share
        );
        return Ok(());
    }
    let named: Vec<NamedPortal> =
        found.portals().iter().enumerate().map(|(i, p)| NamedPortal { name: format!("P{}", i + 1), corners: p.corners() }).collect();
    print_table(&named, &found.coverage);
    if !scene.portals.is_empty() {
        let own = found.coverage_of(scene.portals.portals());
        eprintln!("the scene's own {} portals: {:.1}% of the sky light crosses none of them", scene.portals.len(), 100.0 * own.uncovered_share());
    }
    let format = args.format.unwrap_or(match args.output.as_ref().and_then(|p| p.extension()).and_then(|e| e.to_str()) {
        Some("pbrt") => PortalFormat::Pbrt,
        _ => PortalFormat::Mitsuba,
    });
    let comment = format!(
        "Portals found by `skyport portals` for {source} ({} camera paths, seed {}):\n{:.2}% of the sky light reaching the camera crosses none of them.",
        found.paths,
        args.seed,
        100.0 * found.coverage.uncovered_share()
    );
    let text = match format {
        PortalFormat::Mitsuba => mitsuba_portals(&named, &comment),
        PortalFormat::Pbrt => pbrt_portals(&named, &comment),
    };
    match &args.output {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
            eprintln!("wrote {} portals to {}", named.len(), path.display());
        }
        None => print!("{text}"),
    }
    Ok(())
}

/// A point as `(x, y, z)` with 4 significant digits.
fn point(p: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", p.x, p.y, p.z)
}

/// The table of found portals: corners, size, area and share of the light.
fn print_table(portals: &[NamedPortal], coverage: &Coverage) {
    eprintln!("| portal | corners (counter-clockwise seen from inside) | size | area | share of sky light |");
    eprintln!("| --- | --- | --- | --- | --- |");
    for (i, p) in portals.iter().enumerate() {
        let [p0, p1, _, p3] = p.corners;
        let (a, b) = ((p1 - p0).length(), (p3 - p0).length());
        eprintln!(
            "| {} | {} | {a:.4} x {b:.4} | {:.4} | {:.2}% |",
            p.name,
            p.corners.map(point).join(" "),
            a * b,
            100.0 * coverage.share(i)
        );
    }
    eprintln!("| none | | | | {:.2}% |", 100.0 * coverage.uncovered_share());
}
