//! `dermis sweep --paths`: texture space (each preset, culled or not) against screen space
//! at each view and size.

use crate::cmd::prelude::*;

/// Runs the paths sweep.
pub fn run(
    scene: &Scene,
    output: &std::path::Path,
    views: &[View],
    sizes: &[u32],
    repeats: usize,
    region: Option<[f64; 4]>,
    replot: bool,
) -> dermis::Result<()> {
    use dermis_lab::study::paths;
    std::fs::create_dir_all(output).map_err(|e| dermis::Error::Io { path: output.to_path_buf(), source: e })?;
    let write = |name: &str, text: String| -> dermis::Result<()> {
        let p = output.join(name);
        std::fs::write(&p, text).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
        println!("wrote {}", p.display());
        Ok(())
    };
    let (ms, machine) = if replot {
        let p = output.join("paths.csv");
        let text = std::fs::read_to_string(&p).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
        (paths::from_csv(&text)?, "(replotted from paths.csv)".to_string())
    } else {
        let ctx = Context::new(&ContextDesc::default())?;
        let n = views.len() * sizes.len() * paths::paths().len();
        let bar = indicatif::ProgressBar::new(n as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let settings = dermis_lab::truth::TruthSettings::default();
        let truth = |s: &Scene| dermis_lab::truth::output::cached(s, &settings);
        let (ms, heat) = paths::run(&ctx, scene, views, sizes, repeats, region, &truth, |m| {
            bar.set_message(format!("{} {} {}: {:.0} ms", m.view.name(), m.size, m.path, m.frame_ms));
            bar.inc(1);
        })?;
        bar.finish_and_clear();
        // Side by side: texture space's heat map left, screen space's right.
        for a in heat.iter().filter(|h| h.path == paths::HEAT_MAP_PATHS[0]) {
            let Some(b) =
                heat.iter().find(|h| h.path == paths::HEAT_MAP_PATHS[1] && h.view == a.view && h.size == a.size)
            else {
                continue;
            };
            let n = a.size as usize;
            // A grey rule of 4 pixels between them.
            let mut px = Vec::with_capacity((2 * n + 4) * n * 3);
            for y in 0..n {
                px.extend_from_slice(&a.rgb8[y * n * 3..(y + 1) * n * 3]);
                px.extend_from_slice(&[128; 12]);
                px.extend_from_slice(&b.rgb8[y * n * 3..(y + 1) * n * 3]);
            }
            let p = output.join(format!("heat_{}_{}_texture_vs_screen.png", a.view.name(), a.size));
            dermis::image_io::save_png_atomic(&p, 2 * a.size + 4, a.size, image::ColorType::Rgb8, &px)?;
            println!("wrote {}", p.display());
        }
        let (_, driver) = ctx.driver_info();
        write("paths.csv", paths::csv(&ms))?;
        (ms, format!("{} ({driver})", ctx.device_name()))
    };
    write("paths.md", paths::markdown(&ms, &machine))?;
    let mut sizes: Vec<u32> = ms.iter().filter(|m| m.error.is_some()).map(|m| m.size).collect();
    sizes.sort();
    sizes.dedup();
    for s in sizes {
        let png = output.join(format!("paths_{s}.png"));
        match paths::plot(
            &ms,
            s,
            &png,
            &format!(
                "dermis: image error against frame time, {s}² (texture: circles, filled = culled; screen: triangles)"
            ),
        ) {
            Ok(()) => println!("wrote {}", png.display()),
            Err(e) => eprintln!("dermis: no plot: {e}"),
        }
    }
    Ok(())
}
