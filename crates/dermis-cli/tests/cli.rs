//! The `dermis` binary as a user runs it: outputs replaced whole or not at all, the notes it
//! prints, `init`.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;

use dermis::scene::format::keys;

/// A fresh temporary path for this test binary.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dermis-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn render_never_leaves_a_partial_png() {
    // An existing output stays intact when rendering fails before writing.
    let out = tmp("existing.png");
    std::fs::write(&out, b"previous image").unwrap();
    let bin = env!("CARGO_BIN_EXE_dermis");
    let status =
        std::process::Command::new(bin).args(["render", "/nonexistent/scene.toml", "-o"]).arg(&out).output().unwrap();
    assert!(!status.status.success());
    assert!(String::from_utf8_lossy(&status.stderr).contains("/nonexistent/scene.toml"));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous image");
    // And a successful render replaces it whole (temporary file, then rename).
    let status = std::process::Command::new(bin)
        .args(["render", "-o"])
        .arg(&out)
        .env("DERMIS_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (768, 768));
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn the_cli_says_when_it_adds_the_key_light() {
    let dir = common::out_dir("scene_defaults");
    let scene = dir.join("no_light.toml");
    std::fs::write(&scene, "mesh = \"builtin\"\n[material]\nbake_size = 32\n[quality]\nlight_map = 64\nshadow_map = 64\n[output]\nwidth = 32\nheight = 32\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["render"])
        .arg(&scene)
        .arg("-o")
        .arg(dir.join("no_light.png"))
        .env("DERMIS_VALIDATION", "1")
        .env_remove("RUST_LOG")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let notes: Vec<&str> = stderr.lines().filter(|l| l.contains("default key light")).collect();
    assert_eq!(notes.len(), 1, "one line about the default key light:\n{stderr}");
    assert!(notes[0].starts_with("dermis: ") && notes[0].contains("no_light.toml"), "{stderr}");
    assert!(!stderr.contains("validation"), "{stderr}");
    // `dermis init` prints the template, and -o writes it once.
    let init = std::process::Command::new(env!("CARGO_BIN_EXE_dermis")).arg("init").output().unwrap();
    assert!(init.status.success());
    assert_eq!(String::from_utf8(init.stdout).unwrap(), keys::template());
    let file = dir.join("init.toml");
    let _ = std::fs::remove_file(&file);
    let run = |force: bool| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_dermis"));
        c.args(["init", "-o"]).arg(&file);
        if force {
            c.arg("--force");
        }
        c.output().unwrap().status.success()
    };
    assert!(run(false));
    assert!(!run(false), "an existing file is not overwritten");
    assert!(run(true));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), keys::template());
}
