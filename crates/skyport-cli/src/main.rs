//! `skyport`: the command-line front end. A thin layer over the `skyport` library: this file
//! parses the command line and hands it to the subcommand's module in [`commands`], which
//! uses the shared argument groups of [`args`] and the helpers beside them (progress bars,
//! image output, checkpoints, interruption, measuring, plots and strips).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod args;
mod checkpoint;
mod commands;
mod font;
mod gpu;
mod interrupt;
mod measure;
mod output;
mod plot;
mod progress;
mod strip;
mod timed;

use commands::{bench, compare, demo, merge, portals, reference, render};

/// The command line: one subcommand.
#[derive(Parser)]
#[command(name = "skyport", version, about = "A path tracer for interiors lit by a dome through portals")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
enum Command {
    /// Render a scene (Mitsuba XML, pbrt-v4, or a plain OBJ/PLY/glTF mesh) or the built-in demo to OpenEXR and PNG.
    Render(render::RenderArgs),
    /// Compare an image against a reference: MSE, RMSE, relMSE, mean ratio, non-finite pixels.
    Compare(compare::CompareArgs),
    /// The built-in demo (or any scene): dome versus portal sampling at equal samples, each
    /// measured against a converged reference, as a table and bench's labelled strip of
    /// images and error maps.
    Demo(demo::DemoArgs),
    /// Compare strategies against a reference at equal samples and equal time: tables (MD,
    /// CSV), a convergence plot and a labelled strip of images and error maps.
    Bench(bench::BenchArgs),
    /// Render a converged reference with the most robust strategy, in passes, resumable.
    Reference(reference::ReferenceArgs),
    /// Combine renders of disjoint samples (`render --pass I/N`) into one image, weighted by
    /// sample count; bit-exact when each input's .state file is beside it.
    Merge(merge::MergeArgs),
    /// Find the openings through which the sky lights what the camera sees and write
    /// portals for them (Mitsuba 3 or pbrt-v4 syntax), with the share of light each carries
    /// and the share no portal covers.
    Portals(portals::PortalsArgs),
}

/// Runs the subcommand; exit code 0, 1 on an error, 130 when interrupted (see [`interrupt`]).
fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Reference(args) => reference::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Portals(args) => portals::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<interrupt::Interrupted>().is_some() => {
            eprintln!("{e:#}");
            ExitCode::from(interrupt::EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
