//! Open a window on a scene (the built-in default when none is given): orbit, zoom, move
//! the key light, switch each effect, cycle presets and maps, read per-pass GPU times.

use super::prelude::*;

/// `dermis view`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Default: the built-in head.
    pub scene: Option<PathBuf>,
    /// Window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x768", value_parser = parse_size)]
    pub size: [u32; 2],
    /// Wait for vertical blank (default: present as fast as dermis renders).
    #[arg(long)]
    pub vsync: bool,
    /// Keys to press before the first frame, comma-separated (e.g. "3,m" for blur off, light map).
    #[arg(long, value_delimiter = ',')]
    pub keys: Vec<String>,
    /// Write a screenshot (to --output) after this many frames, then exit.
    #[arg(long)]
    pub screenshot_after: Option<u32>,
    /// Exit after this many frames and print the frame rate.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Screenshot file (F12 writes numbered files beside it).
    #[arg(short, long, default_value = "dermis-view.png")]
    pub output: PathBuf,
    /// Ask the window system for a new size after N frames, as N:WIDTHxHEIGHT (tests the
    /// swapchain rebuild).
    #[arg(long, value_parser = parse_resize)]
    pub resize_after: Option<(u32, [u32; 2])>,
    /// Start with the camera spinning.
    #[arg(long)]
    pub spin: bool,
    /// Where the diffusion runs (default: the scene's; key `D` switches it).
    #[arg(long, value_enum)]
    pub diffusion: Option<DiffusionArg>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { scene, size, vsync, mut keys, screenshot_after, frames, output, resize_after, spin, diffusion } = args;
    let mut scene = scene_or_default(scene.as_deref())?;
    if let Some(d) = diffusion {
        scene.quality.diffusion = d.mode();
    }
    if spin {
        keys.insert(0, "o".into());
    }
    let opts =
        dermis_viewer::ViewerOptions { size, vsync, keys, screenshot_after, frames, screenshot: output, resize_after };
    let report = dermis_viewer::run(scene, opts)?;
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
        let list: Vec<String> = report.memory.iter().map(|(f, b)| format!("frame {f}: {:.1} MB", mb(*b))).collect();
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
