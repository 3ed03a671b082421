//! `dermis sweep --truth`: every quality knob's image error against the ground truth, its
//! time and memory, the default preset's error decomposed and its heat maps.

use crate::cmd::prelude::*;

/// Runs the truth sweep.
pub fn run(
    scene: &Scene,
    output: &std::path::Path,
    quick: bool,
    shadows: bool,
    samples: usize,
    repeats: usize,
) -> dermis::Result<()> {
    use dermis_lab::study::truth as st;
    use dermis_lab::truth::{self, output as out};
    truth::check_size(scene)?;
    let bar = indicatif::ProgressBar::new(scene.output[1] as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("truth {bar:40} {pos}/{len} rows, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let (t, cached) = out::render_cached(scene, &Default::default(), &|d, n| {
        bar.set_length(n);
        bar.set_position(d);
    })?;
    bar.finish_and_clear();
    println!("truth: {:.1} s{}", t.seconds, if cached { " (from the cache)" } else { "" });
    std::fs::create_dir_all(output).map_err(|e| dermis::Error::Io { path: output.to_path_buf(), source: e })?;
    out::save(&t, output, scene.exposure as f64, dermis_lab::study::background_rgb8())?;
    let ctx = Context::new(&ContextDesc::default())?;
    let rows = if shadows { st::shadow_grid() } else { st::grid(quick) };
    let bar = indicatif::ProgressBar::new(rows.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let ms = st::run(&ctx, scene, &t, &rows, samples, repeats, |_, m| {
        bar.set_message(format!("{}: image {:.4}", st::describe(&m.row.quality), m.image.rel_l2_all));
        bar.inc(1);
    })?;
    bar.finish();
    let machine = format!("{} ({})", ctx.device_name(), ctx.driver_info().1);
    let write = |name: &str, text: String| -> dermis::Result<()> {
        let p = output.join(name);
        std::fs::write(&p, text).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
        println!("wrote {}", p.display());
        Ok(())
    };
    write("sweep_truth.csv", st::csv(&ms))?;
    let mut md = st::markdown(&ms, &machine, t.seconds);
    md.push_str("\n## The default preset's error, decomposed\n\n");
    md.push_str(&st::decomposition(&ms));
    print!("{}", st::decomposition(&ms));
    write("sweep_truth.md", md)?;
    match st::plot(&ms, &output.join("sweep_truth.png"), "dermis: image error against the truth vs GPU time") {
        Ok(()) => println!("wrote {}", output.join("sweep_truth.png").display()),
        Err(e) => eprintln!("dermis: no plot: {e}"),
    }
    // The default preset's heat maps.
    let mut s = scene.clone();
    s.quality = dermis::scene::Quality::default();
    let mut r = Renderer::new(&ctx, &s)?;
    let c = dermis_lab::study::compare_with_truth(&mut r, &s, &t)?;
    let (w, h) = (t.width, t.height);
    for (name, px) in [
        ("gpu_default.png", c.gpu_rgb8.clone()),
        ("heat_map_default.png", truth::compare::heat_map(&t, &c.relative, 0.2)),
        ("flip_default.png", truth::compare::heat_map(&t, &c.flip, 0.5)),
    ] {
        dermis::image_io::save_png_atomic(&output.join(name), w, h, image::ColorType::Rgb8, &px)?;
        println!("wrote {}", output.join(name).display());
    }
    Ok(())
}
