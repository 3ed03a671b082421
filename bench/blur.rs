//! `cargo bench`: what early-Z culling saves in the texture-space blur.
//!
//! For the built-in head and (when present) the real scan, over five views (front,
//! profile, back, close-up, far away), criterion measures the GPU time of the blur
//! (timestamp queries, through `iter_custom`) unculled, culled, and as a 1-tap pass of the
//! same size (the floor: a pass that does almost no work per texel). Then a summary table
//! is printed and written to `target/bench/RESULTS.md`, with per view:
//! the culled fraction of covered texels, unculled and culled blur time, their ratio, and
//! the culling efficiency (unculled − culled) / (unculled × culled fraction): 1.0 when the
//! time saved is exactly proportional to the texels culled. Both blurs skip the gutter
//! outside the mesh (the coverage-weighted dilation leaves it alone), so the unculled blur
//! shades the covered texels and the efficiency is counted on them; the gutter's share of
//! the map is its own column. Then relit frames (the light moving, so every texture-space
//! pass runs), culled against unculled, per head and view; last, a whole frame at the
//! paper's settings with its per-pass breakdown, and the frame plan against a forced full
//! pipeline.
//!
//! Times are medians over repeats measured in this one run; compare ratios, not absolute
//! times, across machines. `DERMIS_BENCH_QUICK=1` shortens everything (fewer repeats).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use dermis::passes::blur::BlurSettings;
use dermis::renderer::{blur_settings, CullCounts};
use dermis::scene::View;
use dermis::{Context, ContextDesc, FrameOptions, FrameTimings, Renderer, Scene};

struct Case {
    head: &'static str,
    scene: Scene,
}

/// The built-in head at the paper's blur (a uniform disc, 16 taps × 2 passes, 1024²): what
/// bench/RESULTS.md measures culling on, as the real-head scene does. The default scene itself
/// runs the `default` preset.
fn builtin_paper() -> Scene {
    let mut s = Scene::builtin_default().expect("default scene");
    s.quality = dermis::scene::Quality { shadow_map: 1024, ..dermis::scene::Quality::seed_blur() };
    s
}

fn cases() -> Vec<Case> {
    let mut v = vec![Case { head: "builtin", scene: builtin_paper() }];
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/lee-perry-smith.toml");
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets/lee-perry-smith/LeePerrySmith.obj");
    if obj.exists() {
        v.push(Case { head: "real", scene: Scene::load(&real).expect("real head scene") });
    } else {
        eprintln!("SKIP real head: {} is not here", obj.display());
    }
    v
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn quick() -> bool {
    std::env::var_os("DERMIS_BENCH_QUICK").is_some()
}

/// One view prepared: the renderer has rendered a frame, so the cull depth is this view's.
struct Prepared {
    renderer: Renderer,
    settings: BlurSettings,
    taps: u32,
    seed: u64,
    cull: CullCounts,
}

fn prepare(ctx: &Context, base: &Scene, view: View) -> Prepared {
    let mut scene = base.clone();
    scene.set_view(view);
    scene.quality.culling = true;
    let mut renderer = Renderer::new(ctx, &scene).expect("renderer");
    renderer.render(&scene, &FrameOptions::default()).expect("frame");
    let cull = renderer.cull_counts().expect("readback");
    Prepared {
        settings: blur_settings(&scene),
        taps: scene.quality.blur_taps,
        seed: scene.quality.seed,
        renderer,
        cull,
    }
}

/// The texture-space passes of a frame: the lighting and the blur.
fn texture_space(t: &FrameTimings) -> f64 {
    t.sum("texture_lighting") + t.sum("blur")
}

/// `repeats` relit frames of `base` at `view`, unculled and culled, interleaved (one
/// renderer each, so that each keeps its culling depth): the key light's intensity is
/// nudged every frame, so the plan relights and blurs under a still camera.
fn relit(
    ctx: &Context,
    base: &Scene,
    view: View,
    repeats: usize,
) -> (Vec<FrameTimings>, Vec<FrameTimings>, CullCounts) {
    let mut scenes = [base.clone(), base.clone()];
    for (s, culling) in scenes.iter_mut().zip([false, true]) {
        s.set_view(view);
        s.quality.culling = culling;
    }
    let mut rs: Vec<Renderer> = scenes.iter().map(|s| Renderer::new(ctx, s).expect("renderer")).collect();
    let light = base.lights[0].radiance;
    let (mut un, mut cu) = (vec![], vec![]);
    for i in 0..=repeats {
        for (k, (s, r)) in scenes.iter_mut().zip(rs.iter_mut()).enumerate() {
            s.lights[0].radiance = light * if i % 2 == 0 { 1.0 } else { 1.0 + 1e-6 };
            let t = r.render(s, &FrameOptions::default()).expect("frame");
            assert!(
                t.plan.lighting && t.plan.cull_blur() == (k == 1),
                "a relit frame, culled only in the culled scene"
            );
            // The first frame draws the UV stretch and warms the pipelines.
            if i > 0 {
                if k == 0 {
                    un.push(t)
                } else {
                    cu.push(t)
                }
            }
        }
    }
    let counts = rs[1].cull_counts().expect("readback");
    (un, cu, counts)
}

#[derive(Clone, Copy)]
enum Variant {
    Unculled,
    Culled,
    OneTap,
}

fn time(p: &mut Prepared, v: Variant) -> f64 {
    let mut s = p.settings;
    let mut taps = p.taps;
    match v {
        Variant::Unculled => s.culling = false,
        Variant::Culled => s.culling = true,
        Variant::OneTap => {
            s.culling = false;
            s.push.tap_count = 1;
            taps = 1;
        }
    }
    p.renderer.time_blur(&s, taps, p.seed).expect("blur")
}

fn bench(c: &mut Criterion) {
    let ctx = Context::new(&ContextDesc::default()).expect("Vulkan context");
    let (_, driver) = ctx.driver_info();
    let device = format!("{} ({})", ctx.device_name(), driver);
    let repeats = if quick() { 3 } else { 7 };
    let mut table = String::new();
    writeln!(
        table,
        "Device: {device}. Blur: {} passes; medians of {repeats} runs; GPU time from timestamps.\n",
        builtin_paper().quality.blur_passes
    )
    .unwrap();
    writeln!(table, "| head | view | culled fraction (covered) | gutter (of the map) | unculled ms | culled ms | culled/unculled | efficiency (covered) | 1-tap ms | (unculled − 1-tap)/unculled |").unwrap();
    writeln!(table, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();

    for case in cases() {
        let mut group = c.benchmark_group(format!("blur/{}", case.head));
        group
            .sampling_mode(SamplingMode::Flat)
            .sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(if quick() { 1 } else { 2 }));
        for view in View::ALL {
            let mut p = prepare(&ctx, &case.scene, view);
            for (name, v) in [("unculled", Variant::Unculled), ("culled", Variant::Culled), ("1-tap", Variant::OneTap)]
            {
                group.bench_function(format!("{}/{name}", view.name()), |b| {
                    b.iter_custom(|iters| {
                        let ms: f64 = (0..iters).map(|_| time(&mut p, v)).sum();
                        Duration::from_secs_f64(ms * 1e-3)
                    })
                });
            }
            // Interleave the variants so drift on a noisy machine hits them alike.
            let (mut un, mut cu, mut one) = (vec![], vec![], vec![]);
            for _ in 0..repeats {
                un.push(time(&mut p, Variant::Unculled));
                cu.push(time(&mut p, Variant::Culled));
                one.push(time(&mut p, Variant::OneTap));
            }
            let (un, cu, one) = (median(un), median(cu), median(one));
            let f = p.cull.culled_blur_fraction().expect("a culled frame draws the blur's depth");
            let gutter = 1.0 - p.cull.covered as f64 / p.cull.texels.max(1) as f64;
            let eff = if f > 0.0 { (un - cu) / (un * f) } else { f64::NAN };
            writeln!(
                table,
                "| {} | {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.3} | {:.2} | {:.2} | {:.3} |",
                case.head,
                view.name(),
                f,
                gutter,
                un,
                cu,
                cu / un,
                eff,
                one,
                (un - one) / un
            )
            .unwrap();
        }
        group.finish();
    }

    // Relit frames: the light moves every frame, so every texture-space pass runs; culled
    // against unculled, per head and view, in one run (interleaved).
    writeln!(
        table,
        "\nRelit frames (the key light nudged every frame, the camera still): culled against unculled, medians of \
         {repeats}. Texture-space passes: the lighting and the blur (the shadow map is the light's, the same either \
         way).\n"
    )
    .unwrap();
    writeln!(table, "| head | view | lighting culled (covered) | blur culled (covered) | texture-space unculled ms | texture-space culled ms | texture-space culled/unculled | frame unculled ms | frame culled ms | frame culled/unculled | largest pass of the culled frame |").unwrap();
    writeln!(table, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|").unwrap();
    for case in cases() {
        for view in View::ALL {
            let (un, cu, counts) = relit(&ctx, &case.scene, view, repeats);
            let (tu, tc) =
                (median(un.iter().map(texture_space).collect()), median(cu.iter().map(texture_space).collect()));
            let (fu, fc) =
                (median(un.iter().map(|t| t.total_ms()).collect()), median(cu.iter().map(|t| t.total_ms()).collect()));
            let largest = cu[0]
                .passes
                .iter()
                .enumerate()
                .map(|(i, (name, _))| (name.clone(), median(cu.iter().map(|t| t.passes[i].1).collect())))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(n, ms)| format!("{n} ({:.0} %)", 100.0 * ms / fc))
                .unwrap_or_default();
            writeln!(
                table,
                "| {} | {} | {:.3} | {:.3} | {tu:.1} | {tc:.1} | {:.3} | {fu:.1} | {fc:.1} | {:.3} | {largest} |",
                case.head,
                view.name(),
                counts.culled_fraction(),
                counts.culled_blur_fraction().expect("a culled frame draws the blur's depth"),
                tc / tu,
                fc / fu
            )
            .unwrap();
        }
    }

    // A whole frame at the paper's settings, per pass.
    let scene = builtin_paper();
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    let mut frames = vec![];
    // Forced full: with the plan, frames after the first reuse the static scene's light map.
    let full = FrameOptions { force_full: true, ..FrameOptions::default() };
    for _ in 0..repeats + 1 {
        frames.push(r.render(&scene, &full).unwrap());
    }
    frames.remove(0); // the first frame warms caches
    writeln!(table, "\nWhole frame, built-in head, default scene (light map {}², {} blur passes, culling {}), medians of {} frames:\n", scene.quality.light_map, scene.quality.blur_passes, if scene.quality.culling { "on" } else { "off" }, frames.len()).unwrap();
    writeln!(table, "| pass | ms |\n|---|---:|").unwrap();
    for (i, (name, _)) in frames[0].passes.iter().enumerate() {
        writeln!(table, "| {name} | {:.2} |", median(frames.iter().map(|f| f.passes[i].1).collect())).unwrap();
    }
    writeln!(table, "| **frame** | **{:.2}** |", median(frames.iter().map(|f| f.total_ms()).collect())).unwrap();

    // The frame plan against a forced full pipeline, per scene, in this one run.
    writeln!(table, "\nFrame plan vs forced full pipeline (whole-frame GPU time, medians of {repeats}):\n").unwrap();
    writeln!(table, "| scene | full ms | planned ms | planned/full | static 2nd frame ms | static/full | plan |")
        .unwrap();
    writeln!(table, "|---|---:|---:|---:|---:|---:|---|").unwrap();
    let mut scenes: Vec<(String, Scene)> = cases().into_iter().map(|c| (c.head.to_string(), c.scene)).collect();
    let backlit = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/lee-perry-smith-backlit.toml");
    if let Ok(s) = Scene::load(&backlit) {
        scenes.push(("real, backlit".into(), s));
    }
    for (name, scene) in scenes {
        let mut r = Renderer::new(&ctx, &scene).unwrap();
        let full_opts = FrameOptions { force_full: true, ..FrameOptions::default() };
        r.render(&scene, &full_opts).unwrap(); // warm the pipelines of both
        let (mut full, mut planned, mut stat) = (vec![], vec![], vec![]);
        let mut plan_line = String::new();
        for _ in 0..repeats {
            full.push(r.render(&scene, &full_opts).unwrap().total_ms());
            r.poison_targets().unwrap(); // forget the last light map: a first frame
            let t = r.render(&scene, &FrameOptions::default()).unwrap();
            planned.push(t.total_ms());
            plan_line = t.passes.iter().map(|p| p.0.clone()).collect::<Vec<_>>().join(" ");
            stat.push(r.render(&scene, &FrameOptions::default()).unwrap().total_ms());
        }
        let (f, p, st) = (median(full), median(planned), median(stat));
        writeln!(table, "| {name} | {f:.1} | {p:.1} | {:.3} | {st:.1} | {:.3} | {plan_line} |", p / f, st / f).unwrap();
    }

    println!("\n{table}");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("RESULTS.md"), &table).unwrap();
    println!("written to {}", out.join("RESULTS.md").display());
}

criterion_group!(benches, bench);
criterion_main!(benches);
