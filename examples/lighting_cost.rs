//! Where the texture-lighting pass spends its time, by variant, against one blur pass, all
//! rows in one run. `cargo run --release --example lighting_cost`.
//!
//! Each row is a relit frame: the key light's intensity is nudged by one part in 10⁶ every
//! frame, so the plan relights (shadow, lighting, blur, final) as under a moving light, with
//! the shader variant the scene calls for; the camera stays, so the culling depth is kept,
//! except in the "camera moving too" row (the eye nudged every frame as well). The "forced full" row runs every pass and
//! variant instead (`FrameOptions::force_full`: transmittance and the spot cone compiled in
//! whatever the scene), as the earlier table did. Medians of 9 frames after one warm-up.
//!
//! `lighting_cost --save DIR` writes, for a few scenes, the final image (RGBA8) and the
//! unblurred light map (f32) of a planned frame; `lighting_cost --compare DIR_A DIR_B`
//! prints how two builds' images differ (max |diff| in /255 and the count of differing
//! pixels; the light map's max relative difference; the culling depth's differing texels,
//! bit for bit).

use std::path::{Path, PathBuf};

use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene, Target};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Renders `s` relit (nudging the key light, and the camera with `move_camera`) `n` times;
/// returns the medians of the lighting pass and of one blur pass, in ms.
fn time(r: &mut Renderer, s: &Scene, opts: &FrameOptions, n: usize, move_camera: bool) -> dermis::Result<(f64, f64)> {
    let mut s = s.clone();
    let base = s.lights[0].radiance;
    let eye = s.camera.position;
    let (mut light, mut blur) = (vec![], vec![]);
    for i in 0..=n {
        s.lights[0].radiance = base * if i % 2 == 0 { 1.0 } else { 1.0 + 1e-6 };
        if move_camera {
            // A new culling depth every frame (the plan keeps it while the camera stays).
            s.camera.position = eye * if i % 2 == 0 { 1.0 } else { 1.0 + 1e-4 };
        }
        let t = r.render(&s, opts)?;
        assert!(t.plan.lighting, "the frame must relight");
        if i > 0 {
            light.push(t.sum("texture_lighting"));
            blur.push(t.sum("blur") / t.plan.blur_passes().max(1) as f64);
        }
    }
    Ok((median(light), median(blur)))
}

type Edit = fn(&mut Scene);

/// The scenes whose images `--save` writes.
fn image_scenes() -> dermis::Result<Vec<(&'static str, Scene)>> {
    let mut v = vec![("default", Scene::builtin_default()?)];
    let mut big = Scene::builtin_default()?;
    big.quality.light_map = 1024;
    v.push(("default_1024", big));
    v.push(("default_backlit", Scene::load(Path::new("assets/default-backlit.toml"))?));
    let mut pcf1 = Scene::builtin_default()?;
    pcf1.quality.pcf_grid = 1;
    v.push(("pcf_grid_1", pcf1));
    let mut culled = Scene::builtin_default()?;
    culled.quality.culling = true;
    v.push(("culling", culled));
    for (name, file) in
        [("real", "assets/lee-perry-smith.toml"), ("real_backlit", "assets/lee-perry-smith-backlit.toml")]
    {
        match Scene::load(Path::new(file)) {
            Ok(s) => v.push((name, s)),
            Err(e) => eprintln!("skip {name}: {e}"),
        }
    }
    Ok(v)
}

fn save(ctx: &Context, dir: &Path) -> dermis::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| dermis::Error::invalid("save", e.to_string()))?;
    for (name, s) in image_scenes()? {
        let mut r = Renderer::new(ctx, &s)?;
        r.render(&s, &FrameOptions::default())?;
        r.save_final_png(&dir.join(format!("{name}.png")))?;
        let (w, h, ch, d) = r.read(Target::LightMapA)?;
        let mut bytes = Vec::with_capacity(12 + d.len() * 4);
        for x in [w, h, ch as u32] {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
        d.iter().for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
        std::fs::write(dir.join(format!("{name}.light_map.f32")), bytes)
            .map_err(|e| dermis::Error::invalid("save", e.to_string()))?;
        let (_, _, _, depth) = r.read(Target::CullDepth)?;
        let bytes: Vec<u8> = depth.iter().flat_map(|v| v.to_le_bytes()).collect();
        std::fs::write(dir.join(format!("{name}.cull_depth.f32")), bytes)
            .map_err(|e| dermis::Error::invalid("save", e.to_string()))?;
        println!("wrote {name}");
    }
    Ok(())
}

fn load_f32(p: &Path) -> Option<Vec<f32>> {
    let b = std::fs::read(p).ok()?;
    Some(b[12..].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
}

fn compare(a: &Path, b: &Path) {
    println!(
        "| scene | final: max diff /255 | final: pixels differing | light map: texels differing | light map: max rel. diff \
         | culling depth: texels differing |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    let mut names: Vec<PathBuf> = std::fs::read_dir(a)
        .expect("dir A")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    names.sort();
    for pa in names {
        let stem = pa.file_stem().unwrap().to_string_lossy().to_string();
        let pb = b.join(pa.file_name().unwrap());
        let (Ok(ia), Ok(ib)) = (image::open(&pa), image::open(&pb)) else { continue };
        let (ia, ib) = (ia.to_rgba8(), ib.to_rgba8());
        let (mut max, mut count) = (0u8, 0usize);
        for (x, y) in ia.pixels().zip(ib.pixels()) {
            let d = x.0.iter().zip(y.0).map(|(p, q)| p.abs_diff(q)).max().unwrap_or(0);
            max = max.max(d);
            count += (d > 0) as usize;
        }
        let lm = |d: &Path| load_f32(&d.join(format!("{stem}.light_map.f32")));
        let (mut lcount, mut lmax) = (0usize, 0f64);
        if let (Some(la), Some(lb)) = (lm(a), lm(b)) {
            for (ta, tb) in la.chunks_exact(4).zip(lb.chunks_exact(4)) {
                let mut differs = false;
                for k in 0..4 {
                    let (p, q) = (ta[k] as f64, tb[k] as f64);
                    if p != q {
                        differs = true;
                        lmax = lmax.max((p - q).abs() / p.abs().max(q.abs()).max(1e-3));
                    }
                }
                lcount += differs as usize;
            }
        }
        let depth = |d: &Path| std::fs::read(d.join(format!("{stem}.cull_depth.f32"))).ok();
        let dcount = match (depth(a), depth(b)) {
            (Some(da), Some(db)) if da.len() == db.len() => {
                da.chunks_exact(4).zip(db.chunks_exact(4)).filter(|(p, q)| p != q).count().to_string()
            }
            _ => "-".into(),
        };
        println!("| {stem} | {max} | {count} of {} | {lcount} | {lmax:.2e} | {dcount} |", ia.width() * ia.height());
    }
}

fn main() -> dermis::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() == 3 && args[0] == "--compare" {
        compare(Path::new(&args[1]), Path::new(&args[2]));
        return Ok(());
    }
    let ctx = Context::new(&ContextDesc::default())?;
    if args.len() == 2 && args[0] == "--save" {
        return save(&ctx, Path::new(&args[1]));
    }
    let base = Scene::builtin_default()?;
    let planned = FrameOptions::default();
    let full = FrameOptions { force_full: true, ..FrameOptions::default() };
    let rows: [(&str, Edit, &FrameOptions); 9] = [
        ("default scene", |_| {}, &planned),
        ("default scene, the camera moving too", |_| {}, &planned),
        ("default scene, forced full", |_| {}, &full),
        ("pcf_grid 1", |s| s.quality.pcf_grid = 1, &planned),
        ("no transmittance", |s| s.material.transmittance = 0.0, &planned),
        ("key light only", |s| s.lights.truncate(1), &planned),
        ("no shadows", |s| s.lights.iter_mut().for_each(|l| l.shadows = false), &planned),
        ("culling on (the blur pass is culled)", |s| s.quality.culling = true, &planned),
        ("light map 1024²", |s| s.quality.light_map = 1024, &planned),
    ];
    println!("| variant | texture_lighting ms | blur pass ms | lighting / blur pass |\n|---|---:|---:|---:|");
    for (name, edit, opts) in rows {
        let mut s = base.clone();
        edit(&mut s);
        let mut r = Renderer::new(&ctx, &s)?;
        let (l, b) = time(&mut r, &s, opts, 9, name.contains("camera moving"))?;
        println!("| {name} | {l:.1} | {b:.1} | {:.2} |", l / b);
    }
    Ok(())
}
