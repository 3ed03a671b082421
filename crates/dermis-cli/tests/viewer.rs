//! `dermis view` in a real window: an Xvfb server of the test's own, lavapipe presenting
//! to it, the validation layer on (the viewer exits non-zero on any message, shutdown and
//! leak check included). Each run writes a screenshot with `--screenshot-after`:
//! - it equals the offscreen renderer's image of the same scene, so the head is there;
//! - each toggle changes it where it should, and only there;
//! - the map views and the text overlay draw what they say;
//! - a resize rebuilds the swapchain and the screenshot has the new size;
//! - real X keyboard and mouse events (xdotool) toggle, orbit, zoom, screenshot and quit.
#![cfg(feature = "viewer")]

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// An Xvfb server on a free display, killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts Xvfb, or says why not: `None` skips the test, except in CI (`CI` set), where a
/// missing Xvfb is a failure of `.ci/run`'s install step.
fn xvfb() -> Option<Xvfb> {
    let spawned = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => {
            assert!(std::env::var_os("CI").is_none(), "CI must install Debian's xvfb: {e}");
            eprintln!("SKIP: no Xvfb ({e}); install Debian's xvfb to run the viewer tests");
            return None;
        }
    };
    // -displayfd writes the display number once the server accepts connections.
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("piped")).read_line(&mut line).expect("Xvfb's display number");
    let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb printed '{line}', not a display number"));
    Some(Xvfb { child, display: format!(":{n}") })
}

struct Shot {
    w: u32,
    h: u32,
    rgba: Vec<u8>,
    stdout: String,
}

impl Shot {
    fn px(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.w + x) * 4) as usize;
        self.rgba[i..i + 4].try_into().expect("4 bytes")
    }
    fn luma(&self, x: u32, y: u32) -> f32 {
        let p = self.px(x, y);
        0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
    }
}

/// Runs `dermis view` with `args` on `x`'s display, validated, and reads its screenshot.
fn view(x: &Xvfb, name: &str, args: &[&str]) -> Shot {
    let out = common::out_dir("viewer").join(format!("{name}.png"));
    let _ = std::fs::remove_file(&out);
    let result = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .arg("view")
        .args(args)
        .arg("-o")
        .arg(&out)
        .env("DISPLAY", &x.display)
        .env("DERMIS_VALIDATION", "1")
        .output()
        .expect("run dermis view");
    let stdout = String::from_utf8_lossy(&result.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "dermis view {args:?} failed ({}):\n{stdout}\n{stderr}", result.status);
    assert!(!stderr.contains("validation"), "validation messages:\n{stderr}");
    let img = image::open(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display())).to_rgba8();
    let (w, h) = img.dimensions();
    Shot { w, h, rgba: img.into_raw(), stdout }
}

const SIZE: &str = "256x256";

fn base_args(keys: &str) -> Vec<String> {
    // h hides the text, so that the images compare pixel for pixel.
    ["--size", SIZE, "--screenshot-after", "5", "--keys", &format!("h,{keys}")].map(String::from).to_vec()
}

fn run(x: &Xvfb, name: &str, keys: &str) -> Shot {
    let args = base_args(keys);
    view(x, name, &args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// Pixels that differ by more than `tol` in any channel.
fn differing(a: &Shot, b: &Shot, tol: u8) -> Vec<(u32, u32)> {
    assert_eq!((a.w, a.h), (b.w, b.h));
    let mut v = vec![];
    for y in 0..a.h {
        for x in 0..a.w {
            let (p, q) = (a.px(x, y), b.px(x, y));
            if (0..3).any(|c| p[c].abs_diff(q[c]) > tol) {
                v.push((x, y));
            }
        }
    }
    v
}

/// Pixels of the head: anything but the clear colour.
fn head_pixels(s: &Shot) -> usize {
    let bg = s.px(0, s.h - 1);
    (0..s.h).flat_map(|y| (0..s.w).map(move |x| (x, y))).filter(|&(x, y)| s.px(x, y) != bg).count()
}

fn offscreen(size: [u32; 2]) -> (u32, u32, Vec<u8>) {
    let ctx = common::ctx();
    let mut scene = dermis::Scene::builtin_default().expect("built-in scene");
    scene.output = size;
    let mut r = dermis::Renderer::new(&ctx, &scene).expect("renderer");
    r.render(&scene, &dermis::FrameOptions::default()).expect("render");
    let img = r.read_final_rgba8().expect("read back");
    common::assert_clean(&ctx);
    img
}

#[test]
fn the_viewer_shows_what_the_offscreen_renderer_renders() {
    let Some(x) = xvfb() else { return };
    let shot = run(&x, "baseline", "");
    assert_eq!((shot.w, shot.h), (256, 256));
    assert!(shot.stdout.contains("5 frames"), "{}", shot.stdout);
    let head = head_pixels(&shot);
    assert!(head > 256 * 256 / 4, "only {head} pixels are not background: no head?");
    // Skin: red above green above blue at the image centre.
    let c = shot.px(128, 128);
    assert!(c[0] > c[1] && c[1] > c[2] && c[0] > 60, "centre pixel {c:?} is not skin");
    let (w, h, reference) = offscreen([256, 256]);
    assert_eq!((w, h), (256, 256));
    let r = Shot { w, h, rgba: reference, stdout: String::new() };
    let diff = differing(&shot, &r, 1);
    assert!(
        diff.is_empty(),
        "{} pixels differ from `dermis render` by more than 1/255, first {:?}",
        diff.len(),
        diff[0]
    );
}

#[test]
fn each_toggle_changes_the_image_where_expected() {
    let Some(x) = xvfb() else { return };
    let base = run(&x, "baseline_toggles", "");
    let bg = base.px(0, base.h - 1);

    // 3: blur off. Shading changes on the head; the background does not.
    let blur_off = run(&x, "blur_off", "3");
    let d = differing(&base, &blur_off, 2);
    assert!(d.len() > 500, "blur off changed only {} pixels", d.len());
    assert!(d.iter().all(|&(x, y)| base.px(x, y) != bg), "blur off changed background pixels");

    // 6: specular off. Specular only adds light: nothing gets brighter, the highlights go
    // (the built-in head's are faint at this size: about 650 pixels lose 1–8/255).
    let spec_off = run(&x, "specular_off", "6");
    let (mut darker, mut brighter) = (0, 0);
    for y in 0..base.h {
        for x in 0..base.w {
            let delta = spec_off.luma(x, y) - base.luma(x, y);
            darker += (delta < -1.0) as usize;
            brighter += (delta > 1.0) as usize;
        }
    }
    assert!(darker > 200, "specular off darkened only {darker} pixels");
    assert_eq!(brighter, 0, "specular off brightened {brighter} pixels");

    // 1: shadows off. The nose's shadow on the cheek lights up: the head gets brighter overall.
    let shadows_off = run(&x, "shadows_off", "1");
    let sum = |s: &Shot| (0..s.h).flat_map(|y| (0..s.w).map(move |x| (x, y))).map(|(x, y)| s.luma(x, y)).sum::<f32>();
    assert!(sum(&shadows_off) > sum(&base) * 1.005, "shadows off did not brighten the head");
    assert!(shadows_off.stdout.contains("frames"), "{}", shadows_off.stdout);

    // 8: transmittance off, with the key light turned behind the head (21 steps of 0.15 rad
    // to the left), where light comes through the ears. Transmitted light only adds light.
    // (Front-lit, only the far ear's rim transmits: about 70 pixels.)
    let behind = vec!["left"; 21].join(",");
    let backlit = run(&x, "backlit", &behind);
    let trans_off = run(&x, "transmittance_off", &format!("{behind},8"));
    let d = differing(&backlit, &trans_off, 1);
    assert!(d.len() > 100, "transmittance off changed only {} pixels", d.len());
    assert!(d.iter().all(|&(x, y)| trans_off.luma(x, y) <= backlit.luma(x, y)), "transmittance off brightened a pixel");

    // 4: dilation by the slides' rule instead of coverage weighting: it differs at the UV
    // islands' edges (the ears, the seams), nowhere else.
    let slides = run(&x, "dilate_slides", "4");
    let d = differing(&base, &slides, 2);
    assert!(!d.is_empty() && d.len() < 2000, "slides dilation changed {} pixels", d.len());

    // 5: early-Z culling on. The blur skips texels the camera cannot see: the image stays
    // the same within 1/255 (tests/culling.rs measures this over many views).
    let culling = run(&x, "culling_on", "5");
    let d = differing(&base, &culling, 1);
    assert!(d.is_empty(), "early-Z culling changed {} pixels by more than 1/255", d.len());

    // 7: rim off. The default scene's third light stands behind the head and draws the rim
    // along the silhouette: without it the image only darkens. With the key light turned
    // behind the head too (21 × left), the rim goes and only darkens.
    let rim_off = run(&x, "rim_off", "7");
    let d = differing(&base, &rim_off, 1);
    assert!(!d.is_empty(), "rim off changed nothing, though the default scene has a rim light");
    assert!(d.iter().all(|&(x, y)| rim_off.luma(x, y) <= base.luma(x, y)), "rim off brightened a pixel");
    let behind = vec!["left"; 21].join(",");
    let backlit = run(&x, "backlit", &behind);
    let backlit_no_rim = run(&x, "backlit_rim_off", &format!("{behind},7"));
    let d = differing(&backlit, &backlit_no_rim, 1);
    assert!(d.len() > 50, "rim off changed only {} pixels when backlit", d.len());
    assert!(d.iter().all(|&(x, y)| backlit_no_rim.luma(x, y) <= backlit.luma(x, y)), "rim off brightened a pixel");

    // p: the fast preset (256² light map, 8-tap profile kernel).
    let fast = view(&x, "preset_fast", &["--size", SIZE, "--screenshot-after", "3", "--keys", "h,p"]);
    assert!(fast.stdout.contains("light map 256^2"), "{}", fast.stdout);
    assert!(!differing(&base, &fast, 2).is_empty(), "the preset changed nothing");
}

#[test]
fn map_views_and_the_text_overlay_draw_what_they_say() {
    let Some(x) = xvfb() else { return };
    let base = run(&x, "baseline_maps", "");
    // m: the light map, a square of texture space: nothing like the image of the head.
    let light = run(&x, "map_light", "m");
    assert!(differing(&base, &light, 8).len() > 256 * 256 / 3, "the light map view looks like the final image");
    // Six m's: the early-Z mask with culling on (5): red (culled) and green (blurred) texels.
    let mask = run(&x, "map_early_z", "5,m,m,m,m,m,m");
    let (mut red, mut green) = (0, 0);
    for y in 0..mask.h {
        for x in 0..mask.w {
            let p = mask.px(x, y);
            red += (p[0] > 200 && p[1] < 100) as usize;
            green += (p[1] > 200 && p[0] < 180) as usize;
        }
    }
    assert!(red > 1000 && green > 1000, "mask: {red} red and {green} green pixels");
    // The text: without h the top-left panel holds near-white glyph pixels.
    let hud = view(&x, "hud", &["--size", "640x480", "--screenshot-after", "5"]);
    let white = (0..80).flat_map(|y| (0..400).map(move |x| (x, y))).filter(|&(x, y)| hud.px(x, y)[2] > 200).count();
    assert!(white > 500, "only {white} text pixels in the overlay");
}

#[test]
fn a_resize_rebuilds_the_swapchain() {
    let Some(x) = xvfb() else { return };
    let shot = view(&x, "resized", &["--size", "200x150", "--resize-after", "2:300x240", "--screenshot-after", "8"]);
    assert_eq!((shot.w, shot.h), (300, 240), "the screenshot has the new size");
    assert!(shot.stdout.contains("2 swapchain build(s)"), "{}", shot.stdout);
    assert!(head_pixels(&shot) > 300 * 240 / 5, "no head after the resize");
}

/// Runs xdotool on `x`'s display; panics if it fails.
fn xdotool(x: &Xvfb, args: &[&str]) -> String {
    let out = Command::new("xdotool").args(args).env("DISPLAY", &x.display).output().expect("xdotool");
    assert!(out.status.success(), "xdotool {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Waits for `path` to exist and to decode (a screenshot is written through a temporary file).
fn wait_for_png(path: &std::path::Path) -> Shot {
    let start = Instant::now();
    loop {
        if let Ok(img) = image::open(path) {
            let img = img.to_rgba8();
            let (w, h) = img.dimensions();
            return Shot { w, h, rgba: img.into_raw(), stdout: String::new() };
        }
        assert!(start.elapsed() < Duration::from_secs(60), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn real_keyboard_and_mouse_events_drive_it() {
    let Some(x) = xvfb() else { return };
    if Command::new("xdotool").arg("version").output().is_err() {
        assert!(std::env::var_os("CI").is_none(), "CI must install Debian's xdotool");
        eprintln!("SKIP: no xdotool (install Debian's xdotool)");
        return;
    }
    let dir = common::out_dir("viewer").join("interactive");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["view", "--size", SIZE, "--frames", "1000000", "-o"])
        .arg(dir.join("shot.png"))
        .env("DISPLAY", &x.display)
        .env("DERMIS_VALIDATION", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start dermis view");
    let start = Instant::now();
    let window = loop {
        let out = Command::new("xdotool").args(["search", "--name", "^dermis$"]).env("DISPLAY", &x.display).output();
        if let Some(id) = out.ok().and_then(|o| String::from_utf8_lossy(&o.stdout).lines().next().map(String::from)) {
            break id;
        }
        // A viewer that exited, or never showed its window, says why in its own output.
        let exited = child.try_wait().expect("poll the viewer").is_some();
        if exited || start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let out = child.wait_with_output().expect("the viewer's output");
            panic!(
                "the viewer's window never appeared ({} after {:.0} s); its stdout:\n{}\nits stderr:\n{}",
                if exited { "it exited" } else { "still running" },
                start.elapsed().as_secs_f64(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    // No window manager: give the window the keyboard focus. X delivers events in order,
    // and the viewer applies each before the frame that follows, so a screenshot key pressed
    // after a toggle shows the toggle.
    xdotool(&x, &["windowfocus", "--sync", &window]);
    let shot = |n: u32| dir.join(format!("shot-{n:03}.png"));
    xdotool(&x, &["key", "h", "F12"]);
    let base = wait_for_png(&shot(1));
    xdotool(&x, &["key", "3", "F12"]);
    let blur_off = wait_for_png(&shot(2));
    assert!(differing(&base, &blur_off, 2).len() > 200, "key 3 (blur off) changed nothing");
    xdotool(&x, &["mousemove", "--window", &window, "60", "128", "mousedown", "1"]);
    for _ in 0..8 {
        xdotool(&x, &["mousemove_relative", "--", "12", "0"]);
    }
    xdotool(&x, &["mouseup", "1", "key", "F12"]);
    let orbited = wait_for_png(&shot(3));
    assert!(differing(&blur_off, &orbited, 2).len() > 2000, "a left drag did not orbit the camera");
    // winit 0.30 on X11 reports an emulated wheel click (xdotool's button 4) twice, for the
    // press and the release (rust-windowing/winit#4386); a real wheel arrives once.
    xdotool(&x, &["click", "4", "key", "F12"]);
    let zoomed = wait_for_png(&shot(4));
    assert!(head_pixels(&zoomed) > head_pixels(&orbited), "the wheel did not zoom in");
    xdotool(&x, &["key", "Escape"]);
    let out = child.wait_with_output().expect("the viewer exits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "Escape: {}\n{stderr}", out.status);
    assert!(!stderr.contains("validation"), "validation messages:\n{stderr}");
}

/// The soak of tests/soak.rs for the viewer: 300 frames with the key light turning (every
/// frame relights and blurs) at a 64² light map. The viewer reports its resident set every
/// 50 frames; after a 50-frame warm-up it may grow by less than 8 MB (the driver issue this
/// guards against added about 250 KB a relit frame: 62 MB here).
#[test]
fn three_hundred_frames_with_the_light_turning_do_not_grow_memory() {
    let Some(x) = xvfb() else { return };
    let dir = common::out_dir("viewer");
    let default = std::fs::read_to_string(common::root().join("assets/default.toml")).unwrap();
    // The default scene leaves the map sizes to the preset; this scene sets them small.
    let small = default.replacen("[quality]\n", "[quality]\nlight_map = 64\nshadow_map = 64\n", 1);
    assert_ne!(small, default, "assets/default.toml has no [quality] table to shrink the maps in");
    let scene = dir.join("soak.toml");
    std::fs::write(&scene, small).unwrap();
    let scene = scene.to_str().unwrap();
    let shot = view(&x, "soak", &[scene, "--size", "128x128", "--keys", "h,l", "--screenshot-after", "300"]);
    assert!(head_pixels(&shot) > 1000, "the last frame has no head ({} head pixels)", head_pixels(&shot));
    let line = shot
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("resident set: "))
        .unwrap_or_else(|| panic!("the viewer printed no resident set:\n{}", shot.stdout));
    println!("viewer soak, resident set: {line}");
    let mb: Vec<(u32, f64)> = line
        .split(", ")
        .map(|e| {
            let (f, m) = e.strip_prefix("frame ").and_then(|e| e.split_once(": ")).expect("frame N: X MB");
            (f.parse().unwrap(), m.trim_end_matches(" MB").parse().unwrap())
        })
        .collect();
    let at = |frame: u32| mb.iter().find(|m| m.0 == frame).unwrap_or_else(|| panic!("no sample at frame {frame}")).1;
    let grew = at(300) - at(50);
    assert!(grew < 8.0, "the viewer's resident set grew by {grew:.1} MB from frame 50 to 300: {line}");
}
