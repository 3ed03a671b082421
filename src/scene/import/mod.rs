//! Meshes and textures from files, and out to files: OBJ ([`mesh`], through tobj), glTF 2.0
//! and GLB ([`gltf`]), material textures ([`texture`]), and OBJ/GLB export ([`export`]).

pub mod export;
pub mod gltf;
pub mod mesh;
pub mod texture;
