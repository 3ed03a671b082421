//! `dermis`: the command-line renderer, a thin layer over the library and the lab. Each
//! command is a module of [`cmd`] with its own arguments.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;

#[derive(Parser)]
#[command(name = "dermis", version, about = "Real-time texture-space skin rendering on Vulkan")]
struct Cli {
    #[command(subcommand)]
    cmd: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The accuracy study: run a grid of blur settings, measure each against the float64
    /// reference convolution with d'Eon's profile, and write sweep.csv, sweep.md, the
    /// error-vs-time plot sweep.png (Pareto front marked) and heat_map.png. With --truth,
    /// every quality knob against the ground truth; with --paths, texture space against
    /// screen space.
    Sweep(cmd::sweep::Args),
    /// How cost grows with work: frame and per-pass GPU time against light-map size, mesh
    /// triangles, lights and output size, one at a time, with fitted exponents (time ∝
    /// size^k), GPU memory, scaling.csv, scaling.md and a log-log plot scaling.png.
    BenchScale(cmd::bench_scale::Args),
    /// The ground truth: the scene rendered on the CPU in float64 (exact visibility by ray
    /// casting, diffusion integrated over the surface), written as truth_diffuse.exr,
    /// truth_full.exr and their PNGs; then the GPU path's image of the same scene measured
    /// against it (error.txt, heat_map.png, flip.png, gpu.png). Cached by a hash of the scene.
    Truth(cmd::truth::Args),
    /// Print the Vulkan devices, the one dermis picks, its driver and the limits dermis uses.
    Info,
    /// Write the built-in head for other tools: head.obj + head.mtl, head.glb, its baked maps
    /// as PNGs, and scene.toml, which renders it as `dermis render` does.
    Export(cmd::export::Args),
    /// Check a mesh file (OBJ, glTF, GLB) for what dermis needs: its size, its textures, and
    /// whether its UVs can carry the diffusion (collapsed, overlapping, flipped, outside
    /// [0, 1]); where they cannot, make the diffusion atlas dermis would use and check it.
    Check(cmd::check::Args),
    /// Write a scene with every key at its default, commented (a scene needs only `mesh` and
    /// what differs from these). To stdout, or to a file with -o.
    Init(cmd::init::Args),
    /// Open a window on a scene (the built-in default when none is given): orbit, zoom, move
    /// the key light, switch each effect, cycle presets and maps, read per-pass GPU times.
    #[cfg(feature = "viewer")]
    View(cmd::view::Args),
    /// Render a scene (the built-in default when none is given) to a PNG.
    Render(cmd::render::Args),
}

fn main() -> ExitCode {
    if std::env::var_os("RUST_LOG").is_some() {
        cmd::simple_log();
    }
    let result = match Cli::parse().cmd {
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::BenchScale(a) => cmd::bench_scale::run(a),
        Command::Truth(a) => cmd::truth::run(a),
        Command::Info => cmd::info::run(),
        Command::Export(a) => cmd::export::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Init(a) => cmd::init::run(a),
        #[cfg(feature = "viewer")]
        Command::View(a) => cmd::view::run(a),
        Command::Render(a) => cmd::render::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dermis: {e}");
            ExitCode::FAILURE
        }
    }
}
