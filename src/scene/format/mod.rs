//! The scene file format: TOML with every key listed ([`keys`]), read with each problem's
//! line ([`read`](self)), and the value checks a scene built in code gets too ([`validate`]).

pub mod file;
pub mod keys;
mod read;
pub mod validate;
