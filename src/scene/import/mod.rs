//! Meshes and textures from files, and out to files: OBJ ([`mesh`], through tobj), glTF 2.0
//! and GLB ([`gltf`]), material textures ([`texture`]), OBJ/GLB export ([`export`]), and
//! the unit a mesh is in ([`units`]).

pub mod export;
pub mod gltf;
pub mod mesh;
pub mod texture;
pub mod units;
