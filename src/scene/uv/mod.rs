//! UV space: whether a mesh's UVs can carry the diffusion ([`check`]), the diffusion atlas
//! made where they cannot ([`atlas`]), and exact rasterization at UVs ([`raster`]), which
//! the bakes and the CPU references share.

pub mod atlas;
pub mod check;
pub mod flatten;
pub mod raster;
