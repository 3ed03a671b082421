//! Maps baked into UV space: procedural material maps ([`maps`], re-exported here) and the
//! terms baked from the mesh's own geometry by ray casting ([`geometry`] over [`raycast`]).

pub mod geometry;
pub mod maps;
pub mod raycast;

pub use maps::*;
