//! Where the texture-lighting pass spends its time, by variant, against one blur pass: the
//! default scene forced full (every pass every frame), medians of 9 frames per row, all rows
//! in one run. `cargo run --release --example lighting_cost`.

use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> dermis::Result<()> {
    let ctx = Context::new(&ContextDesc::default())?;
    let base = Scene::builtin_default()?;
    let full = FrameOptions { force_full: true, ..FrameOptions::default() };
    type Edit = fn(&mut Scene);
    let rows: [(&str, Edit); 6] = [
        ("default scene", |_| {}),
        ("pcf_grid 1", |s| s.quality.pcf_grid = 1),
        ("no transmittance", |s| s.material.transmittance = 0.0),
        ("key light only", |s| s.lights.truncate(1)),
        ("no shadows", |s| s.lights.iter_mut().for_each(|l| l.shadows = false)),
        ("culling on", |s| s.quality.culling = true),
    ];
    println!("| variant | texture_lighting ms | blur pass ms | lighting / blur pass |\n|---|---:|---:|---:|");
    for (name, edit) in rows {
        let mut s = base.clone();
        edit(&mut s);
        let mut r = Renderer::new(&ctx, &s)?;
        r.render(&s, &full)?;
        let (mut light, mut blur) = (vec![], vec![]);
        for _ in 0..9 {
            let t = r.render(&s, &full)?;
            light.push(t.sum("texture_lighting"));
            blur.push(t.sum("blur") / s.quality.blur_passes.max(1) as f64);
        }
        let (l, b) = (median(light), median(blur));
        println!("| {name} | {l:.1} | {b:.1} | {:.2} |", l / b);
    }
    Ok(())
}
