//! A long run through the API, as a turntable render or an engine would do it: the built-in
//! head at 256² light and shadow maps and a 128² output, the key light turning a little
//! every frame (so every frame relights and blurs), and the process's resident set printed
//! every 100 frames. `tests/soak.rs` is the bounded version that CI runs.
//!
//! ```sh
//! cargo run --release --example soak -- 2000          # frames (default 1000)
//! DERMIS_VALIDATION=1 cargo run --release --example soak
//! ```

use dermis::scene::LightKind;
use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene};

fn main() -> dermis::Result<()> {
    let frames: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1000);
    let ctx = Context::new(&ContextDesc::default())?;
    let mut scene = Scene::builtin_default()?;
    scene.quality.light_map = 256;
    scene.quality.shadow_map = 256;
    scene.output = [128, 128];
    let mut renderer = Renderer::new(&ctx, &scene)?;
    let key = scene.key_light().expect("the default scene has a key light");
    let LightKind::Directional { to_light } = scene.lights[key].kind else { unreachable!("directional") };
    let mb = || dermis_lab::process::resident_set_bytes().map_or(f64::NAN, |b| b as f64 / 1048576.0);
    for f in 0..=frames {
        let turn = glam::Mat3::from_rotation_y(f as f32 * 0.01);
        scene.lights[key].kind = LightKind::Directional { to_light: turn * to_light };
        let t = renderer.render(&scene, &FrameOptions::default())?;
        assert!(t.plan.lighting, "a moving light relights every frame");
        if f % 100 == 0 {
            println!(
                "frame {f:5}: resident set {:7.1} MB, {} live GPU allocations",
                mb(),
                ctx.live_allocations().len()
            );
        }
    }
    let msgs = ctx.validation_log().take();
    if !msgs.is_empty() {
        return Err(dermis::Error::Unsupported(format!("{} validation messages: {}", msgs.len(), msgs.join("\n"))));
    }
    Ok(())
}
