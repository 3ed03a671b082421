//! The backlit look on the real head (`assets/lee-perry-smith-backlit.toml`, skipped with a
//! printed reason where the scan is absent), measured from the GPU's final images with and
//! without transmittance and without the rim light (`dermis_lab::study::backlit`), each pixel's
//! surface classified by ray casts (its inward thickness along −N and its openness), 256²:
//!
//! - at least 80 % of the transmitted light falls where the body is under 15 mm thick (the
//!   scan's ear and nostrils, and its cheeks and eyelids, which are shells over the mouth
//!   and the eye sockets); none on parts over 30 mm thick beyond the blur's reach (6 mm) of
//!   a thin part;
//! - the ear glows: its mean red gain is at least 3/255;
//! - at most 1 % of the rim light falls on creases (openness under 0.8).

use crate::common;

use dermis::Scene;
use dermis_lab::study::backlit::{self, CREASE_OPENNESS, THICK_MM, THIN_MM};
use glam::Vec3;

#[test]
fn backlit_real_head_transmits_through_thin_parts_and_keeps_the_rim_off_creases() {
    let Some(dir) = common::real_head() else {
        println!("skipped: the real head is not in ../shared/assets");
        return;
    };
    let _ = dir;
    let path = common::root().join("assets/lee-perry-smith-backlit.toml");
    let mut scene = Scene::load(&path).unwrap();
    scene.output = [256, 256];
    // The default preset's light map: at 256² the blur (6 mm at the ears) is 3 texels and
    // carries the ear's light over more of the head beside it (80 % measured).
    scene.quality.light_map = 512;
    let ctx = common::ctx();
    let img = backlit::render(&ctx, &scene).unwrap();
    common::assert_clean(&ctx);
    let geo = backlit::pixel_geometry(&scene, 256, 256);
    let reach = scene.material.max_radius_mm / scene.mm_per_unit;
    let f = backlit::measure(&img, &geo, (Vec3::new(1.85, 1.4, -0.3), 0.95), reach);
    backlit::write_pngs(&common::out_dir("backlit"), "real_", &img, Some(&geo)).unwrap();
    println!("{f}");
    assert!(f.skin_pixels > 10_000 && f.ear_pixels > 100, "{} skin, {} ear pixels", f.skin_pixels, f.ear_pixels);
    assert!(f.transmitted_total > 1.0, "nothing transmitted ({})", f.transmitted_total);
    assert!(
        f.transmitted_share[0] >= 0.8,
        "{:.1} % of the transmitted light where the body is under {THIN_MM} mm",
        100.0 * f.transmitted_share[0]
    );
    assert_eq!(
        f.thick_pixels_gaining,
        0,
        "{} pixels over {THICK_MM} mm thick, beyond the blur's reach of thin parts, gain light ({:.3} %)",
        f.thick_pixels_gaining,
        100.0 * f.transmitted_thick_beyond_reach
    );
    assert!(f.ear_red_gain >= 3.0, "the ear's mean red gain is {:.2}/255", f.ear_red_gain);
    assert!(f.rim_total > 100.0, "no rim light ({})", f.rim_total);
    assert!(
        f.rim_in_creases <= 0.01,
        "{:.2} % of the rim light on creases (openness < {CREASE_OPENNESS})",
        100.0 * f.rim_in_creases
    );
}
