//! How many fragment-shader lanes a raster of the mesh in UV space runs per covered texel,
//! counting lavapipe's 4 × 4 blocks: each triangle shades every block it touches, partly
//! covered or not. `cargo run --release --example uv_raster_blocks`. The texture-lighting
//! pass lights the light map in a full-screen pass (one lane per texel) for this reason.

use std::collections::HashSet;
use std::path::Path;

fn main() -> dermis::Result<()> {
    let mut scenes = vec![("built-in head", dermis::Scene::builtin_default()?)];
    match dermis::Scene::load(Path::new("assets/lee-perry-smith.toml")) {
        Ok(s) => scenes.push(("real head", s)),
        Err(e) => eprintln!("skip the real head: {e}"),
    }
    println!(
        "| mesh | light map | triangles | covered texels | blocks shaded (sum over triangles) | lanes per texel |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, s) in scenes {
        for size in [256u32, 512, 1024] {
            let (mut texels, mut blocks) = (0usize, 0usize);
            let mut last = usize::MAX;
            let mut touched: HashSet<(u32, u32)> = HashSet::new();
            dermis::scene::uv::raster::for_each_texel(&s.mesh, size, size, |h| {
                if h.tri != last {
                    blocks += touched.len();
                    touched.clear();
                    last = h.tri;
                }
                texels += 1;
                touched.insert((h.x / 4, h.y / 4));
            });
            blocks += touched.len();
            println!(
                "| {name} | {size}² | {} | {texels} | {blocks} | {:.2} |",
                s.mesh.indices.len() / 3,
                (blocks * 16) as f64 / texels.max(1) as f64
            );
        }
    }
    Ok(())
}
