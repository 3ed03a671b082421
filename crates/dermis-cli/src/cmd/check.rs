//! Check a mesh file (OBJ, glTF, GLB) for what dermis needs: its size, its textures, and
//! whether its UVs can carry the diffusion (collapsed, overlapping, flipped, outside
//! [0, 1]); where they cannot, make the diffusion atlas dermis would use and check it.

use super::prelude::*;

/// `dermis check`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The mesh file.
    pub mesh: PathBuf,
    /// Millimetres per mesh unit (default: the file's own unit, glTF's metre, or for an OBJ
    /// the one that makes it a head's size).
    #[arg(long)]
    pub mm_per_unit: Option<f32>,
    /// Make the atlas even when the mesh's UVs pass.
    #[arg(long)]
    pub atlas: bool,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let Args { mesh, mm_per_unit, atlas } = args;
    print!("{}", dermis::scene::uv::check::check_mesh_file(&mesh, mm_per_unit, atlas)?);
    Ok(())
}
