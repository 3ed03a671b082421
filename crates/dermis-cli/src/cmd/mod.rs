//! One module a command; what they share (argument parsers, scene loading, the logger).

pub mod bench_scale;
pub mod check;
pub mod export;
pub mod info;
pub mod init;
pub mod render;
pub mod sweep;
pub mod truth;
#[cfg(feature = "viewer")]
pub mod view;

use std::path::Path;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::ValueEnum;
use dermis::scene::{LoadOptions, View};
use dermis::{Result, Scene};

/// What every command module imports.
pub mod prelude {
    pub use std::path::PathBuf;

    pub use dermis::scene::{LoadOptions, View};
    pub use dermis::{Context, ContextDesc, FrameOptions, Renderer, Result, Scene};

    #[cfg(feature = "viewer")]
    pub use super::parse_resize;
    pub use super::{load_with, parse_region, parse_size, scene_or_default, tell, view_parser, DiffusionArg, OnOff};
}

/// The scene file given, or the built-in default scene.
pub fn scene_or_default(path: Option<&Path>) -> Result<Scene> {
    match path {
        Some(s) => load(s),
        None => Scene::builtin_default(),
    }
}

/// `--diffusion`: texture space (the paper) or screen space (the peer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DiffusionArg {
    /// Texture space (the paper).
    Texture,
    /// Screen space (Jimenez's separable peer).
    Screen,
}

impl DiffusionArg {
    /// The library's mode.
    pub fn mode(self) -> dermis::scene::Diffusion {
        match self {
            DiffusionArg::Texture => dermis::scene::Diffusion::Texture,
            DiffusionArg::Screen => dermis::scene::Diffusion::Screen,
        }
    }
}

/// On or off, for switches that default to the scene's setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// `--view`: the names of [`View`], listed in `--help` and checked by clap.
pub fn view_parser() -> impl TypedValueParser<Value = View> {
    PossibleValuesParser::new(std::iter::once(View::Scene).chain(View::ALL).map(View::name))
        .map(|s| View::parse(&s).expect("clap accepted only the listed names"))
}

/// `--region X0,Y0,X1,Y1`.
pub fn parse_region(s: &str) -> Result<[f64; 4], String> {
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

/// `WIDTHxHEIGHT`.
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s.split_once('x').ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let n = |v: &str| v.parse::<u32>().ok().filter(|v| (1..=16384).contains(v)).ok_or(format!("bad size '{s}'"));
    Ok([n(w)?, n(h)?])
}

#[cfg(feature = "viewer")]
/// `N:WIDTHxHEIGHT`.
pub fn parse_resize(s: &str) -> Result<(u32, [u32; 2]), String> {
    let (n, size) = s.split_once(':').ok_or_else(|| format!("'{s}' is not N:WIDTHxHEIGHT"))?;
    Ok((n.parse().map_err(|_| format!("bad frame count '{n}'"))?, parse_size(size)?))
}

/// Loads a scene file and tells the user what it left to dermis (no light: the default key
/// light), whatever RUST_LOG says.
pub fn load(path: &Path) -> dermis::Result<Scene> {
    load_with(path, &LoadOptions::default(), None)
}

/// [`load`] with [`LoadOptions`], and `mm_per_unit` (`--mm-per-unit`) over the scene's.
pub fn load_with(path: &Path, opts: &LoadOptions, mm_per_unit: Option<f32>) -> dermis::Result<Scene> {
    let mut file = dermis::scene::SceneFile::load(path)?;
    if mm_per_unit.is_some() {
        file.mm_per_unit = mm_per_unit;
    }
    let (scene, notes) = file.resolve_with_notes(path.parent().unwrap_or(Path::new(".")), path, opts)?;
    tell(path, &notes);
    Ok(scene)
}

/// Prints what dermis decided while loading `path`, one line a note.
pub fn tell(path: &Path, notes: &[String]) {
    for n in notes {
        eprintln!("dermis: {}: {n}", path.display());
    }
}

/// Minimal stderr logger for RUST_LOG (level names: error, warn, info, debug).
pub fn simple_log() {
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
