//! How cost grows with work: frame and per-pass GPU time against light-map size, mesh
//! triangles, lights and output size, one at a time, with fitted exponents (time ∝
//! size^k), GPU memory, scaling.csv, scaling.md and a log-log plot scaling.png.

use super::prelude::*;

/// `dermis bench-scale`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Default: the built-in head.
    pub scene: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "scaling")]
    pub output: PathBuf,
    /// Fewer points (light maps to 2048², two subdivisions).
    #[arg(long)]
    pub quick: bool,
    /// Frames per point for the median time.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { scene, output, quick, repeats } = args;
    let scene = scene_or_default(scene.as_deref())?;
    let ctx = Context::new(&ContextDesc::default())?;
    let bar = indicatif::ProgressBar::new(dermis_lab::scaling::point_count(quick) as u64);
    let points = dermis_lab::scaling::run(&ctx, &scene, repeats, quick, |p| {
        bar.set_message(format!("{} {}: {:.0} ms", p.axis.name(), p.size, p.frame_ms));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let (_, driver) = ctx.driver_info();
    dermis_lab::scaling::write(&points, &output, &format!("{} ({driver})", ctx.device_name()))?;
    println!("wrote {}/scaling.csv, scaling.md, scaling.png", output.display());
    Ok(())
}
