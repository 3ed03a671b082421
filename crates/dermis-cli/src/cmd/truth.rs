//! The ground truth: the scene rendered on the CPU in float64 (exact visibility by ray
//! casting, diffusion integrated over the surface), written as truth_diffuse.exr,
//! truth_full.exr and their PNGs; then the GPU path's image of the same scene measured
//! against it (error.txt, heat_map.png, flip.png, gpu.png). Cached by a hash of the scene.

use super::prelude::*;

/// `dermis truth`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Default: the built-in head.
    pub scene: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "truth")]
    pub output: PathBuf,
    /// Output size, WIDTHxHEIGHT (default: the scene's).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<[u32; 2]>,
    /// Camera: the scene's, or a standard view around its target.
    #[arg(long, default_value = "scene", value_parser = view_parser())]
    pub view: View,
    /// Surface sample spacing, in standard deviations of each Gaussian of the profile.
    #[arg(long, default_value_t = 0.5)]
    pub spacing: f64,
    /// Only the truth: no GPU render, no error.
    #[arg(long)]
    pub no_compare: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { scene, output, size, view, spacing, no_compare } = args;
    let mut scene = scene_or_default(scene.as_deref())?;
    if let Some(s) = size {
        scene.output = s;
    }
    scene.set_view(view);
    truth_command(&scene, &output, spacing, !no_compare)
}

/// The truth (cached), its files, and the GPU image's error against it.
fn truth_command(scene: &Scene, output: &std::path::Path, spacing: f64, compare: bool) -> dermis::Result<()> {
    use dermis_lab::truth::{self, output as out};
    let settings = truth::TruthSettings { spacing, ..Default::default() };
    truth::check_size(scene)?;
    let bar = indicatif::ProgressBar::new(scene.output[1] as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("truth {bar:40} {pos}/{len} rows, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let (t, cached) = out::render_cached(scene, &settings, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })?;
    bar.finish_and_clear();
    let skin = t.skin.iter().filter(|s| **s).count();
    if cached {
        println!(
            "truth from the cache ({}), {skin} skin pixels (it took {:.1} s)",
            out::cache_dir().display(),
            t.seconds
        );
    } else {
        println!("truth: {}x{}, {skin} skin pixels, {:.1} s", t.width, t.height, t.seconds);
    }
    for name in out::save(&t, output, scene.exposure as f64, dermis_lab::study::background_rgb8())? {
        println!("wrote {}", output.join(name).display());
    }
    if !compare {
        return Ok(());
    }
    let ctx = Context::new(&ContextDesc::default())?;
    let mut r = Renderer::new(&ctx, scene)?;
    let c = dermis_lab::study::compare_with_truth(&mut r, scene, &t)?;
    let (w, h) = (t.width, t.height);
    let png = |name: &str, px: &[u8]| -> dermis::Result<()> {
        dermis::image_io::save_png_atomic(&output.join(name), w, h, image::ColorType::Rgb8, px)?;
        println!("wrote {}", output.join(name).display());
        Ok(())
    };
    png("gpu.png", &c.gpu_rgb8)?;
    png("heat_map.png", &truth::compare::heat_map(&t, &c.relative, 0.2))?;
    png("flip.png", &truth::compare::heat_map(&t, &c.flip, 0.5))?;
    let e = &c.error;
    let text = format!(
        "scene quality: {}\n\
         machine: {} ({})\n\
         skin pixels: {}\n\
         diffuse relative L2: {:.4} (R {:.4}, G {:.4}, B {:.4})\n\
         diffuse p99 relative error: {:.4}\n\
         FLIP (mean over skin): {:.4}\n\
         truth time: {:.1} s\n",
        dermis_lab::study::truth::describe(&scene.quality),
        ctx.device_name(),
        ctx.driver_info().1,
        e.pixels,
        e.rel_l2_all,
        e.rel_l2[0],
        e.rel_l2[1],
        e.rel_l2[2],
        e.p99,
        e.flip.unwrap_or(f64::NAN),
        t.seconds
    );
    print!("{text}");
    let p = output.join("error.txt");
    std::fs::write(&p, text).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
    Ok(())
}
