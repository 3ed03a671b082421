//! The accuracy study: run a grid of blur settings, measure each against the float64
//! reference convolution with d'Eon's profile, and write sweep.csv, sweep.md, the
//! error-vs-time plot sweep.png (Pareto front marked) and heat_map.png.

use super::prelude::*;

mod paths;
mod truth;

/// `dermis sweep`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Default: the built-in head.
    pub scene: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "sweep")]
    pub output: PathBuf,
    /// A smaller grid (for a quick look).
    #[arg(long)]
    pub quick: bool,
    /// Covered texels sampled for the error.
    #[arg(long, default_value_t = 3000)]
    pub samples: usize,
    /// Frames per setting for the median time.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Measure the final image against the ground truth (`dermis truth`) over every
    /// quality knob, instead of the blur alone against the light map's convolution:
    /// sweep_truth.csv, sweep_truth.md (with the default preset's error decomposed),
    /// sweep_truth.png and the default preset's heat maps.
    #[arg(long)]
    pub truth: bool,
    /// With --truth: only the shadow lookup's rows (the presets; the normal offset point
    /// sampled against the receiver-plane bias and the footprint average, offsets,
    /// footprints, shadow maps), each with its error over the shadow-edge band.
    #[arg(long, requires = "truth")]
    pub shadows: bool,
    /// With --truth: the image size, WIDTHxHEIGHT.
    #[arg(long, value_parser = parse_size, default_value = "512x512")]
    pub size: [u32; 2],
    /// With --truth: redraw sweep_truth.png from the sweep_truth.csv already in the
    /// output folder (nothing is rendered).
    #[arg(long)]
    pub replot: bool,
    /// Texture space against screen space: every diffusion path (texture space at each
    /// preset, culled and unculled; the screen-space peer) at --views and --sizes: frame
    /// and diffusion time, and the image error where the truth of that view and size is
    /// cached (`dermis truth --view V --size S` makes it). paths.csv, paths.md, paths.png.
    #[arg(long, conflicts_with = "truth")]
    pub paths: bool,
    /// With --paths: output sides (square images), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "512,1024,2048")]
    pub sizes: Vec<u32>,
    /// With --paths: views, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "front,profile,back,close,far", value_parser = view_parser())]
    pub views: Vec<View>,
    /// With --paths: a box of the image, X0,Y0,X1,Y1 in fractions of its width and height
    /// (y down), whose error is measured apart (the backlit ear).
    #[arg(long, value_parser = parse_region)]
    pub region: Option<[f64; 4]>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { scene, output, quick, shadows, samples, repeats, truth, size, replot, paths, sizes, views, region } =
        args;
    if paths {
        let scene = scene_or_default(scene.as_deref())?;
        return paths::run(&scene, &output, &views, &sizes, repeats, region, replot);
    }
    if truth && replot {
        let p = output.join("sweep_truth.csv");
        let text = std::fs::read_to_string(&p).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
        let ms = dermis_lab::study::truth::from_csv(&text)?;
        let png = output.join("sweep_truth.png");
        dermis_lab::study::truth::plot(&ms, &png, "dermis: image error against the truth vs GPU time")?;
        println!("wrote {}", png.display());
        return Ok(());
    }
    let mut scene = scene_or_default(scene.as_deref())?;
    if truth {
        scene.output = size;
        return truth::run(&scene, &output, quick, shadows, samples, repeats);
    }
    let ctx = Context::new(&ContextDesc::default())?;
    let grid = dermis_lab::study::default_grid(&scene, quick);
    let bar = indicatif::ProgressBar::new(grid.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let ms = dermis_lab::study::run(&ctx, &scene, &grid, samples, repeats, |_, m| {
        bar.set_message(format!(
            "{:?} {} taps x{}: err {:.3}",
            m.setting.kernel,
            m.setting.taps,
            m.setting.passes,
            m.error()
        ));
        bar.inc(1);
    })?;
    bar.finish();
    std::fs::create_dir_all(&output).map_err(|e| dermis::Error::Io { path: output.clone(), source: e })?;
    let (_, driver) = ctx.driver_info();
    let machine = format!("{} ({driver})", ctx.device_name());
    let write = |name: &str, text: String| -> dermis::Result<()> {
        let p = output.join(name);
        std::fs::write(&p, text).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
        println!("wrote {}", p.display());
        Ok(())
    };
    write("sweep.csv", dermis_lab::study::csv(&ms))?;
    write("sweep.md", dermis_lab::study::markdown(&ms, &machine))?;
    match dermis_lab::study::plot(&ms, &output.join("sweep.png"), "dermis: blur error against GPU time") {
        Ok(()) => println!("wrote {}", output.join("sweep.png").display()),
        Err(e) => eprintln!("dermis: no plot: {e}"),
    }
    let q = &scene.quality;
    let default = dermis_lab::study::Setting {
        light_map: q.light_map,
        taps: q.blur_taps,
        passes: q.blur_passes,
        kernel: q.kernel,
        fp32: q.fp32_light_map,
    };
    let p = dermis_lab::study::heat_map(&ctx, &scene, default, samples * 4, &output.join("heat_map.png"))?;
    println!("wrote {}", p.display());
    Ok(())
}
