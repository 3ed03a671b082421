//! Bad input gets a clear, typed error that names the file and the problem; nothing
//! panics, and no half-built GPU object outlives an error (the leak check stays clean).

use crate::common;

use std::path::{Path, PathBuf};

use dermis::gpu::{vk, Buffer, MemoryLocation};
use dermis::scene::{Mesh, SceneFile, TexelFormat, TextureData};
use dermis::{Error, Renderer, Scene};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dermis-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn obj_error(name: &str, bytes: &[u8]) -> String {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    let e = Mesh::load_obj(&p).expect_err(name);
    assert!(matches!(e, Error::Asset { .. }), "{name}: {e:?}");
    let s = e.to_string();
    assert!(s.contains(name), "{name}: the error does not name the file: {s}");
    s
}

#[test]
fn obj_loader_errors() {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n";
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.obj", vec![], "empty"),
        ("blank.obj", b"\n\n# nothing\n".to_vec(), "no triangles"),
        ("malformed.obj", b"v 0 0 zero\nf 1 2 3\n".to_vec(), "parse"),
        ("out_of_range.obj", format!("{tri}f 1/1/1 2/2/1 9/3/1\n").into_bytes(), ""),
        ("nan.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n".to_vec(), "NaN"),
        // Bytes that are not UTF-8 are read as common tools read them (tests/any_head.rs);
        // where they stand for a number, the number does not parse.
        ("not_utf8.obj", vec![b'v', b' ', 0xff, 0xfe, b'\n'], "parse"),
    ];
    for (name, bytes, needle) in cases {
        let e = obj_error(name, &bytes);
        println!("{name}: {e}");
        assert!(e.contains(needle), "{name}: {e}");
    }
    // Normals are optional (computed); so are UVs (a generated atlas: tests/any_head.rs).
    let p = tmp("no_normals.obj");
    std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n").unwrap();
    assert!(Mesh::load_obj(&p).is_ok());
    // A 2 GB claim: refused from its size alone, before reading.
    let p = tmp("huge.obj");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(2 << 30).unwrap();
    let e = Mesh::load_obj(&p).unwrap_err().to_string();
    println!("huge.obj: {e}");
    assert!(e.contains("huge.obj") && e.contains("limit"), "{e}");
    std::fs::remove_file(&p).unwrap();
    // Missing.
    let e = Mesh::load_obj(Path::new("/nonexistent/head.obj")).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/head.obj"), "{e}");
}

/// A PNG's signature, IHDR chunk for a `w` × `h` RGBA8 image, an empty IDAT and IEND (each
/// with its CRC): a header that claims the size, and no pixels.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for chunk in [ihdr, b"IDAT".to_vec(), b"IEND".to_vec()] {
        png.extend_from_slice(&(chunk.len() as u32 - 4).to_be_bytes());
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    png
}

#[test]
fn texture_loader_errors() {
    let e = TextureData::load(Path::new("/nonexistent/albedo.png"), TexelFormat::Srgba8).unwrap_err().to_string();
    assert!(e.contains("albedo.png"), "{e}");
    let p = tmp("corrupt.png");
    std::fs::write(&p, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
    let e = TextureData::load(&p, TexelFormat::Srgba8).unwrap_err().to_string();
    println!("corrupt.png: {e}");
    assert!(e.contains("corrupt.png") && e.contains("decode"), "{e}");
    let p = tmp("too_wide.png");
    image::save_buffer(&p, &vec![0u8; 9000], 9000, 1, image::ColorType::L8).unwrap();
    let e = TextureData::load(&p, TexelFormat::R8).unwrap_err().to_string();
    println!("too_wide.png: {e}");
    assert!(e.contains("too_wide.png") && e.contains("9000"), "{e}");
    // Headers that claim a size past MAX_TEXTURE_SIDE are refused from the header alone: a
    // PNG of nothing but its IHDR claiming 60000 × 60000 RGBA (14 GB decoded).
    let p = tmp("huge_header.png");
    std::fs::write(&p, png_header(60_000, 60_000)).unwrap();
    let e = TextureData::load(&p, TexelFormat::Srgba8).unwrap_err().to_string();
    println!("huge_header.png: {e}");
    assert!(e.contains("huge_header.png") && e.contains("60000x60000 is outside 1..=8192"), "{e}");
    assert_eq!(dermis::scene::import::texture::MAX_TEXTURE_SIDE, 8192);
    // 16-bit and grey images are accepted and converted (stated behaviour, not an error).
    let p = tmp("sixteen.png");
    let px: Vec<u16> = (0..16).map(|i| i * 4000).collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(4, 4, px).unwrap().save(&p).unwrap();
    let t = TextureData::load(&p, TexelFormat::Srgba8).unwrap();
    assert_eq!((t.width, t.height, t.bytes.len()), (4, 4, 64));
    let t = TextureData::load(&p, TexelFormat::R8).unwrap();
    assert_eq!(t.bytes.len(), 16);
    // A scene that names a missing texture fails with that file's name.
    let s = "mesh = \"builtin\"\nmm_per_unit = 45.0\n[material]\nalbedo = \"missing_albedo.png\"\nmax_radius_mm = 6.0\nexponent_range = [10.0, 60.0]\nspecular_scale = 1.0\nrim = 0.5\nf0 = 0.028\nbake_size = 64\ntransmittance = 0.0\n";
    let e = SceneFile::parse(s, Path::new("t.toml"))
        .unwrap()
        .resolve(Path::new("/nonexistent"), Path::new("t.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing_albedo.png"), "{e}");
}

#[test]
fn scene_errors() {
    let bad = |text: &str, needle: &str| {
        let p = Path::new("broken.toml");
        let e = SceneFile::parse(text, p).and_then(|f| f.resolve(Path::new("."), p)).unwrap_err().to_string();
        println!("{needle}: {e}");
        assert!(e.contains("broken.toml") && e.contains(needle), "{e}");
    };
    let head = "mesh = \"builtin\"\nmm_per_unit = 45.0\n";
    bad(&format!("{head}[quality]\nlightmap = 512\n"), "unknown key `lightmap`");
    bad(&format!("{head}[quality]\nlight_map = \"big\"\n"), "quality.light_map = \"big\": expected a whole number");
    bad(&format!("{head}[quality]\nlight_map = -4\n"), "light_map");
    bad(&format!("{head}[output]\nwidth = 0\n"), "output.width");
    bad(&format!("{head}[output]\nwidth = 99999\n"), "output.width");
    bad(&format!("{head}[quality]\nshadow_map = 1000000\n"), "quality.shadow_map");
    bad("mm_per_unit = 45.0\n", "missing `mesh`");
    bad("mesh = \"builtin\"\nmm_per_unit = 0.0\n", "mm_per_unit = 0 must be positive");
    bad(&format!("{head}[[translucent]]\ncolor = [1, 0, 0]\nopacity = 2.0\n"), "opacity");
    bad(
        &format!("{head}[[light]]\nkind = \"spot\"\nposition = [0, 0, 1]\ntarget = [0, 0, 1]\n"),
        "target equals position",
    );
    bad("this is = = not toml", "TOML");
}

#[test]
fn device_limits_and_out_of_memory_are_errors_and_leak_nothing() {
    let ctx = common::ctx();
    let log = ctx.validation_log();
    // A light map over the device's maxImageDimension2D.
    let mut s = Scene::builtin_default().unwrap();
    let limit = ctx.properties().limits.max_image_dimension2_d;
    s.quality.light_map = limit + 1;
    s.quality.shadow_map = 64;
    s.output = [32, 32];
    let e = Renderer::new(&ctx, &s).err().expect("over the device limit");
    println!("light map {}: {e}", limit + 1);
    // The scene check (MAX_SIZE, lavapipe's limit too) refuses it before any image is made.
    assert!(matches!(e, Error::Invalid { .. }) && e.to_string().contains("quality.light_map"), "{e}");
    // An image past the device's own limit is refused by the GPU layer, naming the limit.
    let e = dermis::gpu::Image::new(
        &ctx,
        "too_large",
        dermis::gpu::ImageKind::ColorTarget,
        vk::Format::R8G8B8A8_UNORM,
        limit + 1,
        4,
    )
    .err()
    .expect("over maxImageDimension2D");
    assert!(matches!(e, Error::Invalid { .. }) && e.to_string().contains("maxImageDimension2D"), "{e}");
    // An absurd allocation: out of device memory comes back as an error.
    let e = Buffer::new(&ctx, "absurd", 1 << 50, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly)
        .err()
        .expect("1 PiB");
    println!("1 PiB buffer: {e}");
    assert!(matches!(e, Error::Alloc { .. } | Error::Vk { .. }), "{e:?}");
    // Nothing half-built survives the errors.
    assert_eq!(ctx.live_allocations(), Vec::<String>::new());
    assert_eq!(ctx.allocated_bytes(), Some(0));
    // Validation may warn about the refused allocation itself; nothing else.
    let msgs: Vec<String> = log
        .take()
        .into_iter()
        .filter(|m| {
            !m.contains("absurd") && !m.contains("maxMemoryAllocationSize") && !m.contains("VUID-vkAllocateMemory")
        })
        .collect();
    assert!(msgs.is_empty(), "{msgs:?}");
    drop(ctx);
    let after: Vec<String> = log.take();
    assert!(after.is_empty(), "leaks at shutdown: {after:?}");
}

/// Settings made in code get the checks a scene file gets, at `Renderer::new` and at every
/// frame: `blur_taps = 1000` would read past the blur's 64-entry tap table.
#[test]
fn api_settings_are_validated_like_scene_files() {
    let ctx = common::ctx();
    let mut s = dermis::Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [32, 32];
    let mut bad = s.clone();
    bad.quality.blur_taps = 1000;
    let e = dermis::Renderer::new(&ctx, &bad).err().expect("blur_taps = 1000 must be refused").to_string();
    assert!(e.contains("quality.blur_taps = 1000 is outside 1..=64"), "{e}");
    // A renderer made from a good scene refuses the bad one per frame, and renders on after.
    let mut r = dermis::Renderer::new(&ctx, &s).unwrap();
    let e = r.render(&bad, &dermis::FrameOptions::default()).expect_err("refused per frame").to_string();
    assert!(e.contains("blur_taps"), "{e}");
    bad.quality.pcf_grid = 0;
    bad.mm_per_unit = f32::NAN;
    let e = r.render(&bad, &dermis::FrameOptions::default()).expect_err("refused").to_string();
    assert!(e.contains("3 problems") && e.contains("pcf_grid") && e.contains("mm_per_unit"), "{e}");
    r.render(&s, &dermis::FrameOptions::default()).unwrap();
    // The setter too: a material with a NaN radius is refused and the old one stays.
    let mut m = s.material.clone();
    m.max_radius_mm = f32::NAN;
    let e = r.set_material(&m).expect_err("a NaN radius").to_string();
    assert!(e.contains("material.max_radius_mm"), "{e}");
    r.render(&s, &dermis::FrameOptions::default()).unwrap();
    common::assert_clean(&ctx);
}
