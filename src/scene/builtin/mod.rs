//! dermis's own head, made by code: its shape as a distance field ([`shape`]) and the mesh,
//! atlas and painted maps made from it ([`head`], re-exported here).

pub mod head;
pub mod shape;

pub use head::*;
