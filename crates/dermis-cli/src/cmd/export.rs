//! Write the built-in head for other tools: head.obj + head.mtl, head.glb, its baked maps
//! as PNGs, and scene.toml, which renders it as `dermis render` does.

use super::prelude::*;

/// `dermis export`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// What to export: `builtin`.
    #[arg(value_parser = ["builtin"])]
    pub what: String,
    /// Output folder.
    #[arg(short, long, default_value = "builtin-head")]
    pub output: PathBuf,
    /// Side of the baked maps.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=8192))]
    pub bake_size: u32,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { what: _, output, bake_size } = args;
    for f in dermis::scene::import::export::export_builtin(&output, bake_size)? {
        println!("wrote {}", output.join(f).display());
    }
    Ok(())
}
