//! `dermis`: the command-line renderer. A thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand, ValueEnum};
use dermis::scene::{LoadOptions, View};
use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene};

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
    /// error-vs-time plot sweep.png (Pareto front marked) and heat_map.png.
    Sweep {
        /// Scene file (TOML). Default: the built-in head.
        scene: Option<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "sweep")]
        output: PathBuf,
        /// A smaller grid (for a quick look).
        #[arg(long)]
        quick: bool,
        /// Covered texels sampled for the error.
        #[arg(long, default_value_t = 3000)]
        samples: usize,
        /// Frames per setting for the median time.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Measure the final image against the ground truth (`dermis truth`) over every
        /// quality knob, instead of the blur alone against the light map's convolution:
        /// sweep_truth.csv, sweep_truth.md (with the default preset's error decomposed),
        /// sweep_truth.png and the default preset's heat maps.
        #[arg(long)]
        truth: bool,
        /// With --truth: the image size, WIDTHxHEIGHT.
        #[arg(long, value_parser = parse_size, default_value = "512x512")]
        size: [u32; 2],
        /// With --truth: redraw sweep_truth.png from the sweep_truth.csv already in the
        /// output folder (nothing is rendered).
        #[arg(long)]
        replot: bool,
        /// Texture space against screen space: every diffusion path (texture space at each
        /// preset, culled and unculled; the screen-space peer) at --views and --sizes: frame
        /// and diffusion time, and the image error where the truth of that view and size is
        /// cached (`dermis truth --view V --size S` makes it). paths.csv, paths.md, paths.png.
        #[arg(long, conflicts_with = "truth")]
        paths: bool,
        /// With --paths: output sides (square images), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "512,1024,2048")]
        sizes: Vec<u32>,
        /// With --paths: views, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "front,profile,back,close,far", value_parser = view_parser())]
        views: Vec<View>,
        /// With --paths: a box of the image, X0,Y0,X1,Y1 in fractions of its width and height
        /// (y down), whose error is measured apart (the backlit ear).
        #[arg(long, value_parser = parse_region)]
        region: Option<[f64; 4]>,
    },
    /// How cost grows with work: frame and per-pass GPU time against light-map size, mesh
    /// triangles, lights and output size, one at a time, with fitted exponents (time ∝
    /// size^k), GPU memory, scaling.csv, scaling.md and a log-log plot scaling.png.
    BenchScale {
        /// Scene file (TOML). Default: the built-in head.
        scene: Option<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "scaling")]
        output: PathBuf,
        /// Fewer points (light maps to 2048², two subdivisions).
        #[arg(long)]
        quick: bool,
        /// Frames per point for the median time.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
    /// The ground truth: the scene rendered on the CPU in float64 (exact visibility by ray
    /// casting, diffusion integrated over the surface), written as truth_diffuse.exr,
    /// truth_full.exr and their PNGs; then the GPU path's image of the same scene measured
    /// against it (error.txt, heat_map.png, flip.png, gpu.png). Cached by a hash of the scene.
    Truth {
        /// Scene file (TOML). Default: the built-in head.
        scene: Option<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "truth")]
        output: PathBuf,
        /// Output size, WIDTHxHEIGHT (default: the scene's).
        #[arg(long, value_parser = parse_size)]
        size: Option<[u32; 2]>,
        /// Camera: the scene's, or a standard view around its target.
        #[arg(long, default_value = "scene", value_parser = view_parser())]
        view: View,
        /// Surface sample spacing, in standard deviations of each Gaussian of the profile.
        #[arg(long, default_value_t = 0.5)]
        spacing: f64,
        /// Only the truth: no GPU render, no error.
        #[arg(long)]
        no_compare: bool,
    },
    /// Print the Vulkan devices, the one dermis picks, its driver and the limits dermis uses.
    Info,
    /// Write the built-in head for other tools: head.obj + head.mtl, head.glb, its baked maps
    /// as PNGs, and scene.toml, which renders it as `dermis render` does.
    Export {
        /// What to export: `builtin`.
        #[arg(value_parser = ["builtin"])]
        what: String,
        /// Output folder.
        #[arg(short, long, default_value = "builtin-head")]
        output: PathBuf,
        /// Side of the baked maps.
        #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=8192))]
        bake_size: u32,
    },
    /// Check a mesh file (OBJ, glTF, GLB) for what dermis needs: its size, its textures, and
    /// whether its UVs can carry the diffusion (collapsed, overlapping, flipped, outside
    /// [0, 1]); where they cannot, make the diffusion atlas dermis would use and check it.
    Check {
        /// The mesh file.
        mesh: PathBuf,
        /// Millimetres per mesh unit (for the size it prints).
        #[arg(long, default_value_t = 45.0)]
        mm_per_unit: f32,
        /// Make the atlas even when the mesh's UVs pass.
        #[arg(long)]
        atlas: bool,
    },
    /// Write a scene with every key at its default, commented (a scene needs only `mesh` and
    /// what differs from these). To stdout, or to a file with -o.
    Init {
        /// Scene file to write (refused if it exists, unless --force).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Open a window on a scene (the built-in default when none is given): orbit, zoom, move
    /// the key light, switch each effect, cycle presets and maps, read per-pass GPU times.
    #[cfg(feature = "viewer")]
    View {
        /// Scene file (TOML). Default: the built-in head.
        scene: Option<PathBuf>,
        /// Window size, WIDTHxHEIGHT.
        #[arg(long, default_value = "1024x768", value_parser = parse_size)]
        size: [u32; 2],
        /// Wait for vertical blank (default: present as fast as dermis renders).
        #[arg(long)]
        vsync: bool,
        /// Keys to press before the first frame, comma-separated (e.g. "3,m" for blur off, light map).
        #[arg(long, value_delimiter = ',')]
        keys: Vec<String>,
        /// Write a screenshot (to --output) after this many frames, then exit.
        #[arg(long)]
        screenshot_after: Option<u32>,
        /// Exit after this many frames and print the frame rate.
        #[arg(long)]
        frames: Option<u32>,
        /// Screenshot file (F12 writes numbered files beside it).
        #[arg(short, long, default_value = "dermis-view.png")]
        output: PathBuf,
        /// Ask the window system for a new size after N frames, as N:WIDTHxHEIGHT (tests the
        /// swapchain rebuild).
        #[arg(long, value_parser = parse_resize)]
        resize_after: Option<(u32, [u32; 2])>,
        /// Start with the camera spinning.
        #[arg(long)]
        spin: bool,
        /// Where the diffusion runs (default: the scene's; key `D` switches it).
        #[arg(long, value_enum)]
        diffusion: Option<DiffusionArg>,
    },
    /// Render a scene (the built-in default when none is given) to a PNG.
    Render {
        /// Scene file (TOML). Default: the built-in head.
        scene: Option<PathBuf>,
        /// Output PNG.
        #[arg(short, long, default_value = "dermis.png")]
        output: PathBuf,
        /// Render any mesh (OBJ, glTF, GLB) instead of a scene: its textures or a default skin,
        /// framed automatically.
        #[arg(long, conflicts_with = "scene")]
        mesh: Option<PathBuf>,
        /// Millimetres per unit for --mesh.
        #[arg(long, default_value_t = 45.0)]
        mm_per_unit: f32,
        /// Refuse a texture the mesh file names that cannot be read (default: a warning and
        /// the default skin for that map).
        #[arg(long)]
        strict: bool,
        /// Write every intermediate map as a PNG into this folder.
        #[arg(long)]
        dump: Option<PathBuf>,
        /// Print per-pass GPU times.
        #[arg(long)]
        timings: bool,
        /// Print the frame plan: which passes and shader variants run, and why.
        #[arg(long)]
        plan: bool,
        /// Run every pass and variant, whatever the plan would skip.
        #[arg(long)]
        full: bool,
        /// Camera: the scene's, or a standard view around its target.
        #[arg(long, default_value = "scene", value_parser = view_parser())]
        view: View,
        /// Turn off the specular term.
        #[arg(long)]
        no_specular: bool,
        /// Turn off the rim light.
        #[arg(long)]
        no_rim: bool,
        /// Turn off light transmitted through thin parts.
        #[arg(long)]
        no_transmittance: bool,
        /// Turn off the blur (the final pass reads the unblurred light map).
        #[arg(long)]
        no_blur: bool,
        /// Early-Z culling of the blur (default: the scene's).
        #[arg(long, value_enum)]
        culling: Option<OnOff>,
        /// Where the diffusion runs (default: the scene's `quality.diffusion`).
        #[arg(long, value_enum)]
        diffusion: Option<DiffusionArg>,
    },
}

/// `--diffusion`: texture space (the paper) or screen space (the peer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum DiffusionArg {
    Texture,
    Screen,
}

impl DiffusionArg {
    fn mode(self) -> dermis::scene::Diffusion {
        match self {
            DiffusionArg::Texture => dermis::scene::Diffusion::Texture,
            DiffusionArg::Screen => dermis::scene::Diffusion::Screen,
        }
    }
}

fn main() -> ExitCode {
    if std::env::var_os("RUST_LOG").is_some() {
        simple_log();
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dermis: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(feature = "viewer")]
/// On or off, for switches that default to the scene's setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OnOff {
    On,
    Off,
}

/// `--view`: the names of [`View`], listed in `--help` and checked by clap.
fn view_parser() -> impl TypedValueParser<Value = View> {
    PossibleValuesParser::new(std::iter::once(View::Scene).chain(View::ALL).map(View::name))
        .map(|s| View::parse(&s).expect("clap accepted only the listed names"))
}

fn parse_region(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not X0,Y0,X1,Y1"))?;
    match v[..] {
        [x0, y0, x1, y1]
            if (0.0..=1.0).contains(&x0)
                && (0.0..=1.0).contains(&y1)
                && x0 < x1
                && y0 < y1
                && x1 <= 1.0
                && y0 >= 0.0 =>
        {
            Ok([x0, y0, x1, y1])
        }
        _ => Err(format!("'{s}': four fractions of the image, X0 < X1 and Y0 < Y1, each in [0, 1]")),
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s.split_once('x').ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let n = |v: &str| v.parse::<u32>().ok().filter(|v| (1..=16384).contains(v)).ok_or(format!("bad size '{s}'"));
    Ok([n(w)?, n(h)?])
}

#[cfg(feature = "viewer")]
fn parse_resize(s: &str) -> Result<(u32, [u32; 2]), String> {
    let (n, size) = s.split_once(':').ok_or_else(|| format!("'{s}' is not N:WIDTHxHEIGHT"))?;
    Ok((n.parse().map_err(|_| format!("bad frame count '{n}'"))?, parse_size(size)?))
}

fn run(cli: Cli) -> dermis::Result<()> {
    match cli.cmd {
        #[cfg(feature = "viewer")]
        Command::View {
            scene,
            size,
            vsync,
            mut keys,
            screenshot_after,
            frames,
            output,
            resize_after,
            spin,
            diffusion,
        } => {
            let mut scene = match scene {
                Some(s) => load(&s)?,
                None => Scene::builtin_default()?,
            };
            if let Some(d) = diffusion {
                scene.quality.diffusion = d.mode();
            }
            if spin {
                keys.insert(0, "o".into());
            }
            let opts = dermis::viewer::ViewerOptions {
                size,
                vsync,
                keys,
                screenshot_after,
                frames,
                screenshot: output,
                resize_after,
            };
            let report = dermis::viewer::run(scene, opts)?;
            println!(
                "{} frames in {:.2} s: {:.1} fps, GPU {:.2} ms/frame, light map {}^2, {} swapchain build(s), on {}",
                report.frames,
                report.seconds,
                report.fps(),
                report.gpu_ms,
                report.light_map,
                report.swapchain_builds,
                report.device
            );
            if report.memory.len() > 1 {
                let mb = |b: u64| b as f64 / 1048576.0;
                let list: Vec<String> =
                    report.memory.iter().map(|(f, b)| format!("frame {f}: {:.1} MB", mb(*b))).collect();
                println!("resident set: {}", list.join(", "));
            }
            if !report.validation.is_empty() {
                for m in &report.validation {
                    eprintln!("validation: {m}");
                }
                return Err(dermis::Error::Unsupported(format!(
                    "{} validation message(s) (see above)",
                    report.validation.len()
                )));
            }
            Ok(())
        }
        Command::BenchScale { scene, output, quick, repeats } => {
            let scene = match scene {
                Some(s) => load(&s)?,
                None => Scene::builtin_default()?,
            };
            let ctx = Context::new(&ContextDesc::default())?;
            let bar = indicatif::ProgressBar::new(dermis::scaling::point_count(quick) as u64);
            let points = dermis::scaling::run(&ctx, &scene, repeats, quick, |p| {
                bar.set_message(format!("{} {}: {:.0} ms", p.axis.name(), p.size, p.frame_ms));
                bar.inc(1);
            })?;
            bar.finish_and_clear();
            let (_, driver) = ctx.driver_info();
            dermis::scaling::write(&points, &output, &format!("{} ({driver})", ctx.device_name()))?;
            println!("wrote {}/scaling.csv, scaling.md, scaling.png", output.display());
            Ok(())
        }
        Command::Truth { scene, output, size, view, spacing, no_compare } => {
            let mut scene = match scene {
                Some(s) => load(&s)?,
                None => Scene::builtin_default()?,
            };
            if let Some(s) = size {
                scene.output = s;
            }
            scene.set_view(view);
            truth_command(&scene, &output, spacing, !no_compare)
        }
        Command::Sweep { scene, output, quick, samples, repeats, truth, size, replot, paths, sizes, views, region } => {
            if paths {
                let scene = match scene {
                    Some(s) => load(&s)?,
                    None => Scene::builtin_default()?,
                };
                return paths_sweep(&scene, &output, &views, &sizes, repeats, region, replot);
            }
            if truth && replot {
                let p = output.join("sweep_truth.csv");
                let text = std::fs::read_to_string(&p).map_err(|e| dermis::Error::Io { path: p.clone(), source: e })?;
                let ms = dermis::study::truth::from_csv(&text)?;
                let png = output.join("sweep_truth.png");
                dermis::study::truth::plot(&ms, &png, "dermis: image error against the truth vs GPU time")?;
                println!("wrote {}", png.display());
                return Ok(());
            }
            let mut scene = match scene {
                Some(s) => load(&s)?,
                None => Scene::builtin_default()?,
            };
            if truth {
                scene.output = size;
                return truth_sweep(&scene, &output, quick, samples, repeats);
            }
            let ctx = Context::new(&ContextDesc::default())?;
            let grid = dermis::study::default_grid(&scene, quick);
            let bar = indicatif::ProgressBar::new(grid.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            let ms = dermis::study::run(&ctx, &scene, &grid, samples, repeats, |_, m| {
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
            write("sweep.csv", dermis::study::csv(&ms))?;
            write("sweep.md", dermis::study::markdown(&ms, &machine))?;
            match dermis::study::plot(&ms, &output.join("sweep.png"), "dermis: blur error against GPU time") {
                Ok(()) => println!("wrote {}", output.join("sweep.png").display()),
                Err(e) => eprintln!("dermis: no plot: {e}"),
            }
            let q = &scene.quality;
            let default = dermis::study::Setting {
                light_map: q.light_map,
                taps: q.blur_taps,
                passes: q.blur_passes,
                kernel: q.kernel,
                fp32: q.fp32_light_map,
            };
            let p = dermis::study::heat_map(&ctx, &scene, default, samples * 4, &output.join("heat_map.png"))?;
            println!("wrote {}", p.display());
            Ok(())
        }
        Command::Init { output, force } => {
            let text = dermis::scene::keys::template();
            match output {
                None => print!("{text}"),
                Some(p) => {
                    let io = |e| dermis::Error::Io { path: p.clone(), source: e };
                    let mut f = std::fs::OpenOptions::new();
                    f.write(true);
                    if force {
                        f.create(true).truncate(true);
                    } else {
                        f.create_new(true);
                    }
                    std::io::Write::write_all(&mut f.open(&p).map_err(io)?, text.as_bytes()).map_err(io)?;
                    println!("wrote {}", p.display());
                }
            }
            Ok(())
        }
        Command::Export { what: _, output, bake_size } => {
            for f in dermis::scene::export::export_builtin(&output, bake_size)? {
                println!("wrote {}", output.join(f).display());
            }
            Ok(())
        }
        Command::Check { mesh, mm_per_unit, atlas } => {
            print!("{}", dermis::scene::uv_check::check_mesh_file(&mesh, mm_per_unit, atlas)?);
            Ok(())
        }
        Command::Info => {
            for d in dermis::gpu::list_devices()? {
                let status = if d.rejected.is_empty() {
                    "usable".to_string()
                } else {
                    format!("rejected: {}", d.rejected.join(", "))
                };
                println!("device {}: {} ({:?}) {}", d.index, d.name, d.kind, status);
            }
            let ctx = Context::new(&ContextDesc::default())?;
            let p = ctx.properties();
            let (driver, info) = ctx.driver_info();
            println!("picked: {}", ctx.device_name());
            println!("driver: {driver} {info}");
            println!(
                "api: {}.{}.{}",
                dermis::gpu::vk::api_version_major(p.api_version),
                dermis::gpu::vk::api_version_minor(p.api_version),
                dermis::gpu::vk::api_version_patch(p.api_version)
            );
            let l = &p.limits;
            println!("maxImageDimension2D: {}", l.max_image_dimension2_d);
            println!("maxPushConstantsSize: {}", l.max_push_constants_size);
            println!("maxUniformBufferRange: {}", l.max_uniform_buffer_range);
            println!("maxColorAttachments: {}", l.max_color_attachments);
            println!("timestampPeriod: {} ns", l.timestamp_period);
            println!(
                "validation: {}",
                if ctx.validation_enabled() { "on" } else { "off (DERMIS_VALIDATION=1 turns it on)" }
            );
            Ok(())
        }
        Command::Render {
            scene,
            output,
            mesh,
            mm_per_unit,
            strict,
            dump,
            timings,
            plan,
            full,
            view,
            no_specular,
            no_rim,
            no_transmittance,
            no_blur,
            culling,
            diffusion,
        } => {
            let opts = LoadOptions { strict };
            let mut scene = match (scene, mesh) {
                (Some(s), _) => load_with(&s, &opts)?,
                (None, Some(m)) => {
                    let (scene, notes) = Scene::from_mesh_with(&m, mm_per_unit, &opts)?;
                    for n in notes {
                        eprintln!("dermis: {}: {n}", m.display());
                    }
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
            }
            if timings {
                for (name, ms) in &t.passes {
                    println!("{name:>18}: {ms:9.3} ms");
                }
                println!("{:>18}: {:9.3} ms", "frame", t.total_ms());
            }
            r.save_final_png(&output)?;
            println!("wrote {}", output.display());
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
    }
}

/// Loads a scene file and tells the user what it left to dermis (no light: the default key
/// light), whatever RUST_LOG says.
/// `dermis sweep --truth`.
fn truth_sweep(
    scene: &Scene,
    output: &std::path::Path,
    quick: bool,
    samples: usize,
    repeats: usize,
) -> dermis::Result<()> {
    use dermis::study::truth as st;
    use dermis::truth::{self, output as out};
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
    out::save(&t, output, scene.exposure as f64, dermis::study::background_rgb8())?;
    let ctx = Context::new(&ContextDesc::default())?;
    let rows = st::grid(quick);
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
    let c = dermis::study::compare_with_truth(&mut r, &s, &t)?;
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

/// `dermis sweep --paths`: texture space against screen space at each view and size.
fn paths_sweep(
    scene: &Scene,
    output: &std::path::Path,
    views: &[View],
    sizes: &[u32],
    repeats: usize,
    region: Option<[f64; 4]>,
    replot: bool,
) -> dermis::Result<()> {
    use dermis::study::paths;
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
        let settings = dermis::truth::TruthSettings::default();
        let truth = |s: &Scene| dermis::truth::output::cached(s, &settings);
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

/// `dermis truth`: the truth (cached), its files, and the GPU image's error against it.
fn truth_command(scene: &Scene, output: &std::path::Path, spacing: f64, compare: bool) -> dermis::Result<()> {
    use dermis::truth::{self, output as out};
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
    for name in out::save(&t, output, scene.exposure as f64, dermis::study::background_rgb8())? {
        println!("wrote {}", output.join(name).display());
    }
    if !compare {
        return Ok(());
    }
    let ctx = Context::new(&ContextDesc::default())?;
    let mut r = Renderer::new(&ctx, scene)?;
    let c = dermis::study::compare_with_truth(&mut r, scene, &t)?;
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
        dermis::study::truth::describe(&scene.quality),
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

fn load(path: &std::path::Path) -> dermis::Result<Scene> {
    load_with(path, &LoadOptions::default())
}

fn load_with(path: &std::path::Path, opts: &LoadOptions) -> dermis::Result<Scene> {
    let (scene, notes) = Scene::load_with(path, opts)?;
    for n in notes {
        eprintln!("dermis: {}: {n}", path.display());
    }
    Ok(scene)
}

/// Minimal stderr logger for RUST_LOG (level names: error, warn, info, debug).
fn simple_log() {
    struct L(log::LevelFilter);
    impl log::Log for L {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= self.0
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                eprintln!("[{}] {}", r.level(), r.args());
            }
        }
        fn flush(&self) {}
    }
    let level = std::env::var("RUST_LOG").ok().and_then(|s| s.parse().ok()).unwrap_or(log::LevelFilter::Info);
    let _ = log::set_boxed_logger(Box::new(L(level)));
    log::set_max_level(level);
}
