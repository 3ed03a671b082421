//! Render a scene (the built-in default when none is given) to a PNG.

use super::prelude::*;

/// `dermis render`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Default: the built-in head.
    pub scene: Option<PathBuf>,
    /// Output PNG.
    #[arg(short, long, default_value = "dermis.png")]
    pub output: PathBuf,
    /// Render any mesh (OBJ, glTF, GLB) instead of a scene: its textures or a default skin,
    /// framed automatically.
    #[arg(long, conflicts_with = "scene")]
    pub mesh: Option<PathBuf>,
    /// Millimetres per unit for --mesh (default: the file's own unit, glTF's metre, or for an
    /// OBJ the one that makes it a head's size; the note says which).
    /// With a scene, it overrides the scene's `mm_per_unit`.
    #[arg(long)]
    pub mm_per_unit: Option<f32>,
    /// Refuse a texture the mesh file names that cannot be read (default: a warning and
    /// the default skin for that map).
    #[arg(long)]
    pub strict: bool,
    /// Let a glTF's URIs name files outside its folder or by absolute path (refused by
    /// default).
    #[arg(long)]
    pub allow_any_uri: bool,
    /// Write every intermediate map as a PNG into this folder.
    #[arg(long)]
    pub dump: Option<PathBuf>,
    /// Print per-pass GPU times.
    #[arg(long)]
    pub timings: bool,
    /// Print the image's speckle figure (skin pixels far from their 5x5 median, silhouettes,
    /// the outline's and the occluding contours', excluded; `dermis_lab::speckle`) and write
    /// its map beside the image (`*_speckle.png`).
    #[arg(long)]
    pub speckle: bool,
    /// Print the frame plan: which passes and shader variants run, and why.
    #[arg(long)]
    pub plan: bool,
    /// Run every pass and variant, whatever the plan would skip.
    #[arg(long)]
    pub full: bool,
    /// Camera: the scene's, or a standard view around its target.
    #[arg(long, default_value = "scene", value_parser = view_parser())]
    pub view: View,
    /// Turn off the specular term.
    #[arg(long)]
    pub no_specular: bool,
    /// Turn off the rim light.
    #[arg(long)]
    pub no_rim: bool,
    /// Turn off light transmitted through thin parts.
    #[arg(long)]
    pub no_transmittance: bool,
    /// Turn off the blur (the final pass reads the unblurred light map).
    #[arg(long)]
    pub no_blur: bool,
    /// Early-Z culling of the blur (default: the scene's).
    #[arg(long, value_enum)]
    pub culling: Option<OnOff>,
    /// Where the diffusion runs (default: the scene's `quality.diffusion`).
    #[arg(long, value_enum)]
    pub diffusion: Option<DiffusionArg>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args {
        scene,
        output,
        mesh,
        mm_per_unit,
        strict,
        allow_any_uri,
        dump,
        timings,
        speckle,
        plan,
        full,
        view,
        no_specular,
        no_rim,
        no_transmittance,
        no_blur,
        culling,
        diffusion,
    } = args;
    let opts = LoadOptions { strict, any_uri: allow_any_uri };
    let mut scene = match (scene, mesh) {
        (Some(s), _) => load_with(&s, &opts, mm_per_unit)?,
        (None, Some(m)) => {
            let (scene, notes) = Scene::from_mesh_with(&m, mm_per_unit, &opts)?;
            tell(&m, &notes);
            scene
        }
        (None, None) => Scene::builtin_default()?,
    };
    scene.set_view(view);
    if no_transmittance {
        scene.material.transmittance = 0.0;
    }
    if no_blur {
        scene.quality.blur_passes = 0;
    }
    if let Some(c) = culling {
        scene.quality.culling = c == OnOff::On;
    }
    if let Some(d) = diffusion {
        scene.quality.diffusion = d.mode();
    }
    let mut opts = FrameOptions::default();
    opts.variant.specular = !no_specular;
    opts.variant.rim = !no_rim;
    opts.force_full = full;
    let ctx = Context::new(&ContextDesc::default())?;
    let mut r = Renderer::new(&ctx, &scene)?;
    let t = r.render(&scene, &opts)?;
    if plan {
        print!("{}", t.plan);
        // What the texture-space passes skipped, counted on the culling depth (it waits
        // for the frame; the plan alone says which depth they tested).
        if t.plan.lighting && t.plan.texture_skip != dermis::renderer::TextureSkip::Nothing {
            let c = r.cull_counts()?;
            let gutter = c.texels - c.covered;
            let culled = t.plan.texture_skip == dermis::renderer::TextureSkip::Culled;
            let skipped = if culled { c.skipped } else { gutter };
            println!(
                "texture space skipped:   {:.1} % of the {} texels by the lighting: {} of {} covered texels culled \
                 ({} by each blur pass), {} in the gutter{}",
                100.0 * skipped as f64 / c.texels.max(1) as f64,
                c.texels,
                if culled { c.culled } else { 0 },
                c.covered,
                if culled { c.culled_blur.unwrap_or(0) } else { 0 },
                gutter,
                if culled && skipped < c.culled + gutter { " (the dilation blurs the gutter: it runs)" } else { "" }
            );
        }
    }
    if timings {
        for (name, ms) in &t.passes {
            println!("{name:>18}: {ms:9.3} ms");
        }
        println!("{:>18}: {:9.3} ms", "frame", t.total_ms());
    }
    r.save_final_png(&output)?;
    println!("wrote {}", output.display());
    if speckle {
        let (w, h, rgba) = r.read_final_rgba8()?;
        let (_, _, _, depth) = r.read(dermis::Target::FinalDepth)?;
        let c = scene.camera;
        let skin = dermis_lab::speckle::skin_mask(&depth, w as usize, h as usize, c.near, c.far, c.fov_deg);
        let (figure, map) = dermis_lab::speckle::measure(&rgba, 4, &skin, w as usize, h as usize);
        println!("speckle: {figure}");
        let path = output.with_file_name(format!(
            "{}_speckle.png",
            output.file_stem().map_or("dermis".into(), |s| s.to_string_lossy())
        ));
        dermis::image_io::save_png_atomic(&path, w, h, image::ColorType::Rgb8, &map)?;
        println!("wrote {}", path.display());
    }
    if let Some(dir) = dump {
        for f in r.dump(&scene, &opts, &dir)? {
            println!("wrote {}", dir.join(f).display());
        }
    }
    let log = ctx.validation_log().take();
    for m in &log {
        eprintln!("validation: {m}");
    }
    Ok(())
}
