//! The shape of dermis's built-in head: a signed distance field, in millimetres, built from
//! a few dozen primitives blended smoothly (Quílez's polynomial smooth minimum), which
//! [`crate::scene::builtin`] meshes with surface nets.
//!
//! Why a distance field and not a deformed parametric surface: the features that make a
//! head read as a face are not height fields over one sphere. The nostrils are pits under
//! the nose, the ear is a thin folded plate that stands off the skull with a cavity (the
//! concha) behind its rim, the lips meet in a groove. A field blends each of them into the
//! skull with one line, and its meshing is closed and manifold by construction; the UVs
//! then come from the diffusion atlas, as for any mesh without usable UVs.
//!
//! Axes as the scan: Y up, the face looks toward +Z, the model's left ear at +X. The field
//! is symmetric in X. Origin: the middle of the head at eye level.
//!
//! Landmarks (mm): vertex y = 132, chin y ≈ −100, eyes at y = 16, nose tip z ≈ 118, ears
//! from y ≈ −26 to 36, the neck down to the start of the shoulders, cut flat at
//! [`BOTTOM_MM`] so that the mesh is closed.

use glam::{Vec2, Vec3};

/// Where the body is cut (a flat, closed bottom at the start of the shoulders), mm.
pub const BOTTOM_MM: f32 = -178.0;

/// The box the surface lies in, mm (with a margin of a few millimetres).
pub const BOUNDS_MM: (Vec3, Vec3) = (Vec3::new(-112.0, -183.0, -126.0), Vec3::new(112.0, 138.0, 126.0));

/// Quadratic smooth minimum: `min(a, b)` with the corner rounded over `k` mm.
fn smin(a: f32, b: f32, k: f32) -> f32 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// Smooth maximum (smooth subtraction of `-b`).
fn smax(a: f32, b: f32, k: f32) -> f32 {
    -smin(-a, -b, k)
}

/// An ellipsoid's distance (the bound of Quílez's "ellipsoid" estimate: exact on the axes,
/// close elsewhere, never far off for the mild ratios used here).
fn ellipsoid(p: Vec3, c: Vec3, r: Vec3) -> f32 {
    let q = p - c;
    let k0 = (q / r).length();
    let k1 = (q / (r * r)).length();
    if k1 <= 1e-9 {
        return -r.min_element();
    }
    k0 * (k0 - 1.0) / k1
}

/// A 2-D ellipse's distance (same estimate).
fn ellipse(q: Vec2, r: Vec2) -> f32 {
    let k0 = (q / r).length();
    let k1 = (q / (r * r)).length();
    if k1 <= 1e-9 {
        return -r.min_element();
    }
    k0 * (k0 - 1.0) / k1
}

/// A capsule from `a` to `b` whose radius runs from `ra` to `rb`.
fn capsule(p: Vec3, a: Vec3, b: Vec3, ra: f32, rb: f32) -> f32 {
    let pa = p - a;
    let ba = b - a;
    let t = (pa.dot(ba) / ba.length_squared()).clamp(0.0, 1.0);
    (pa - ba * t).length() - (ra + (rb - ra) * t)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The parts of the head, as distances (mm), for painting the materials.
#[derive(Clone, Copy, Debug, Default)]
pub struct Parts {
    /// The whole surface.
    pub surface: f32,
    /// The ear (plate, helix, lobe, tragus).
    pub ear: f32,
    /// The nose (bridge, tip, alae).
    pub nose: f32,
    /// The lips.
    pub lips: f32,
    /// The closed eyelids.
    pub eyelid: f32,
    /// The neck and shoulders.
    pub neck: f32,
}

/// The ear's frame: origin, backward (along the head), up (along the ear), outward.
struct EarFrame {
    origin: Vec3,
    back: Vec3,
    up: Vec3,
    out: Vec3,
}

fn ear_frame() -> EarFrame {
    // The ear's plane turns 24° off the skull (its back edge stands off it) and leans back 14°.
    let (sa, ca) = 24f32.to_radians().sin_cos();
    let back = Vec3::new(sa, 0.0, -ca);
    let (sb, cb) = 14f32.to_radians().sin_cos();
    let up0 = Vec3::new(0.0, cb, -sb);
    let up = (up0 - back * back.dot(up0)).normalize();
    let mut out = back.cross(up).normalize();
    if out.x < 0.0 {
        out = -out;
    }
    EarFrame { origin: Vec3::new(73.5, 6.0, -9.0), back, up, out }
}

/// Whether a surface point of the ear with normal `n` faces outward, away from the skull
/// (the concha's side, the helix's front), rather than toward it (the ear's back).
pub fn ear_faces_out(p: Vec3, n: Vec3) -> bool {
    let out = ear_frame().out;
    let n = if p.x < 0.0 { Vec3::new(-n.x, n.y, n.z) } else { n };
    n.dot(out) > 0.0
}

/// The ear (the model's left one; the field is mirrored), in the ear's frame: `s` backward,
/// `h` up, `w` outward, mm. Returns its distance.
fn ear(p: Vec3, f: &EarFrame) -> f32 {
    let q = p - f.origin;
    let (s, h, w) = (q.dot(f.back), q.dot(f.up), q.dot(f.out));
    // The outline: an egg 64 mm long, narrower toward the lobe.
    let narrow = 1.0 - 0.28 * smoothstep(4.0, -28.0, h);
    let c = Vec2::new(16.0, 4.0);
    let outline = ellipse(Vec2::new((s - c.x) / narrow, h - c.y), Vec2::new(18.0, 33.0)) * narrow;
    // The plate's mid-surface: dipped toward the head in the concha's bowl and the fossae.
    let concha = Vec2::new(s - 9.0, h + 2.0).length();
    let fossa = Vec2::new(s - 14.0, h - 18.0).length();
    let mid = -4.5 * (-(concha / 8.0).powi(2)).exp() - 2.0 * (-(fossa / 7.0).powi(2)).exp() + 0.10 * s;
    let dw = w - mid;
    // The plate: 3.4 mm of cartilage and skin, rounded off at the outline.
    let plate = {
        let e = Vec2::new(outline.max(0.0), (dw.abs() - 1.7).max(0.0)).length();
        e + outline.max(dw.abs() - 1.7).min(0.0)
    };
    // The helix: a rolled rim inside the outline, from the front top round the back to the
    // lobe; none at the front below the crus (where the tragus is).
    let rim_r = 2.8 + 1.2 * smoothstep(-20.0, 20.0, h);
    let front_gap = smoothstep(8.0, 2.0, s) * smoothstep(14.0, 6.0, h);
    let helix = Vec2::new(outline + rim_r, dw - 1.6).length() - rim_r + 12.0 * front_gap;
    // The antihelix: a lower ridge along an inner arc, on the back and top of the concha,
    // rounded over 3.2 mm (over 2.4 mm, the refined mesh drew its crest as a highlight one
    // pixel wide).
    let inner = ellipse(Vec2::new(s - 16.0, h - 5.0), Vec2::new(9.0, 18.0));
    let anti_mask = smoothstep(9.0, 14.0, s).max(smoothstep(10.0, 18.0, h));
    let antihelix = Vec2::new(inner, dw - 1.0).length() - 3.2 + 8.0 * (1.0 - anti_mask);
    // The lobe: fleshy, 7 mm thick.
    let lobe = {
        let l = Vec3::new(s - 13.0, h + 22.0, dw - 0.3);
        ellipsoid(l, Vec3::ZERO, Vec3::new(8.5, 8.0, 3.6))
    };
    // The tragus, in front of the concha, and the antitragus below it.
    let tragus = ellipsoid(Vec3::new(s, h, w), Vec3::new(1.0, -4.0, 1.5), Vec3::new(3.5, 5.0, 3.0));
    let antitragus = ellipsoid(Vec3::new(s, h, w), Vec3::new(12.0, -13.0, 0.0), Vec3::new(4.5, 3.5, 2.8));
    let mut d = smin(plate, helix, 2.0);
    d = smin(d, antihelix, 1.5);
    d = smin(d, lobe, 4.0);
    d = smin(d, tragus, 3.0);
    smin(d, antitragus, 3.0)
}

/// The head's distance field at `p` (mm), with its parts.
pub fn parts(p: Vec3) -> Parts {
    // Mirror: the model's right side is its left one.
    let p = Vec3::new(p.x.abs(), p.y, p.z);
    let ef = ear_frame();

    // Skull and face.
    let cranium = ellipsoid(p, Vec3::new(0.0, 42.0, -10.0), Vec3::new(76.0, 90.0, 98.0));
    let face = ellipsoid(p, Vec3::new(0.0, -10.0, 36.0), Vec3::new(62.0, 62.0, 55.0));
    let mut d = smin(cranium, face, 28.0);
    // The forehead: a little flatter and more upright than the ellipsoid.
    d = smin(d, ellipsoid(p, Vec3::new(0.0, 52.0, 40.0), Vec3::new(56.0, 40.0, 50.0)), 20.0);
    // The jaw: from its angle under the ear to the chin, and the chin.
    let jaw = capsule(p, Vec3::new(52.0, -50.0, -6.0), Vec3::new(20.0, -88.0, 64.0), 14.0, 12.0);
    d = smin(d, jaw, 22.0);
    let chin = ellipsoid(p, Vec3::new(0.0, -85.0, 79.0), Vec3::new(21.0, 14.0, 14.0));
    d = smin(d, chin, 16.0);
    // Cheekbones and the cheeks' fat over the nasolabial fold.
    d = smin(d, ellipsoid(p, Vec3::new(47.0, 2.0, 62.0), Vec3::new(19.0, 12.0, 17.0)), 20.0);
    d = smin(d, ellipsoid(p, Vec3::new(30.0, -34.0, 74.0), Vec3::new(15.0, 17.0, 12.0)), 12.0);
    d = smin(d, ellipsoid(p, Vec3::new(40.0, -28.0, 50.0), Vec3::new(22.0, 26.0, 24.0)), 26.0);
    // The mouth's arch, which carries the lips forward.
    d = smin(d, ellipsoid(p, Vec3::new(0.0, -54.0, 68.0), Vec3::new(30.0, 22.0, 22.0)), 12.0);
    // The brow ridge.
    let brow = capsule(p, Vec3::new(0.0, 32.0, 87.0), Vec3::new(44.0, 30.0, 70.0), 8.0, 7.0);
    d = smin(d, brow, 12.0);

    // Eye sockets, and the closed eyes in them: the eyeball under the lids, the lids' line.
    let socket = ellipsoid(p, Vec3::new(33.0, 17.0, 84.0), Vec3::new(17.0, 11.0, 11.0));
    d = smax(d, -socket, 8.0);
    let lid = ellipsoid(p, Vec3::new(33.0, 15.5, 67.0), Vec3::new(14.0, 12.5, 13.0));
    // The lids' line: a groove about 1.5 mm deep and 4 mm wide along the lid's front (its
    // frame bent to follow the lid round toward the corners). A slit thinner than the mesher's
    // cell would fold the mesh into a crack; the finer line is the normal map's and the
    // lashes'. Once the mesh was refined to follow it, the groove it had been (2 mm deep,
    // 3 mm wide) darkened the lashes' line to one pixel (17 speckles in the near eye).
    let lid_frame = Vec3::new(p.x, p.y, p.z + 0.04 * (p.x - 33.0) * (p.x - 33.0));
    let lid_line = ellipsoid(lid_frame, Vec3::new(33.0, 13.0, 81.0), Vec3::new(14.0, 2.0, 2.5));
    let eyelid = smax(lid, -lid_line, 1.2);
    d = smin(d, eyelid, 4.0);

    // The nose: a narrow bridge, the tip, the alae; the nostrils are pits from below.
    let nose_bridge = {
        let q = Vec3::new(p.x * 1.6, p.y, p.z);
        capsule(q, Vec3::new(0.0, 22.0, 86.0), Vec3::new(0.0, -15.0, 103.0), 8.0, 10.0)
    };
    let tip = ellipsoid(p, Vec3::new(0.0, -19.0, 104.0), Vec3::new(9.5, 8.5, 9.0));
    let ala = ellipsoid(p, Vec3::new(13.0, -26.0, 95.0), Vec3::new(6.5, 6.5, 8.0));
    // The columella runs from the tip down into the philtrum, so that no slot is left
    // behind it (a slot narrower than the mesher's cell would fold, or open a tunnel).
    let columella = capsule(p, Vec3::new(0.0, -23.0, 103.0), Vec3::new(0.0, -33.0, 91.0), 4.0, 4.8);
    let mut nose = smin(nose_bridge, tip, 6.0);
    nose = smin(nose, ala, 5.0);
    nose = smin(nose, columella, 5.0);
    d = smin(d, nose, 8.0);
    // The pit keeps a wall of about 3 mm to the columella (more than the mesher's cell), so
    // that the wall between them meshes without folding.
    let nostril = ellipsoid(p, Vec3::new(9.4, -30.5, 95.5), Vec3::new(2.6, 2.3, 3.8));
    d = smax(d, -nostril, 1.5);
    // The nasolabial fold: a shallow groove from the ala to the mouth's corner.
    // A groove of about 2 mm (a narrower one is below the mesher's cell and meshes as a crack).
    let fold = capsule(p, Vec3::new(20.0, -27.0, 89.0), Vec3::new(28.0, -54.0, 80.0), 1.8, 2.0);
    d = smax(d, -fold, 5.0);

    // The lips and the mouth's line, in a frame bent round the dental arch (z grows by
    // 0.02 x² mm), so that they curve back toward the mouth's corners; the philtrum above:
    // a low mass with two ridges (the philtral columns) from the columella's base to the
    // peaks of the Cupid's bow, the groove between them; the tubercle in the upper lip's middle.
    let bent = Vec3::new(p.x, p.y, p.z + 0.02 * p.x * p.x);
    let upper = ellipsoid(bent, Vec3::new(0.0, -50.5, 85.0), Vec3::new(21.0, 4.8, 7.2));
    let tubercle = ellipsoid(bent, Vec3::new(0.0, -52.6, 89.8), Vec3::new(5.5, 2.6, 2.8));
    let lower = ellipsoid(bent, Vec3::new(0.0, -61.0, 83.5), Vec3::new(18.5, 5.8, 7.6));
    let lips = smin(smin(upper, tubercle, 2.0), lower, 3.0);
    let philtrum = ellipsoid(p, Vec3::new(0.0, -40.0, 82.0), Vec3::new(15.0, 9.0, 7.5));
    let column = capsule(p, Vec3::new(4.2, -32.5, 92.0), Vec3::new(5.3, -46.0, 90.2), 1.6, 1.6);
    d = smin(d, smin(lips, smin(philtrum, column, 2.5), 4.0), 5.0);
    // The mouth's line: a rounded groove where the lips meet, cut by an ellipsoid 5.2 mm
    // tall, about 2 mm deep (a slit carved deeper reads as a black crack). Its bottom lies in
    // the upper lip's shadow, and seen from above, toward the far corner, the shadowed wall
    // narrows to a line of one or two pixels, which the speckle figure counts: cut 4 mm in
    // and 3.2 mm tall, 40 at the default view; 4 mm in and 4.6 mm tall, 26; now 11.
    let mouth_line = ellipsoid(bent, Vec3::new(0.0, -55.8, 92.6), Vec3::new(19.5, 2.6, 2.3));
    d = smax(d, -mouth_line, 1.8);
    // The fold between the lower lip and the chin (the labiomental sulcus), blended wide and
    // about 6 mm deep, so that the lower lip rolls into it with its underside turned 52° from
    // the front. Carved 2.5 mm deeper, the underside turned 62° away and, lit from above and
    // seen from a little above, drew a black line one or two pixels wide along the lip
    // (39 speckles); carved 4.5 mm deeper, the lip overhangs the fold.
    let sulcus = capsule(p, Vec3::new(0.0, -71.0, 90.5), Vec3::new(13.0, -70.0, 86.5), 2.6, 2.2);
    d = smax(d, -sulcus, 8.0);

    // The ear.
    let ear_d = ear(p, &ef);
    d = smin(d, ear_d, 4.0);

    // The neck, leaning forward a little, and the start of the shoulders; cut flat.
    let neck = {
        let a = Vec3::new(0.0, -40.0, -12.0);
        let b = Vec3::new(0.0, -175.0, -22.0);
        let q = Vec3::new(p.x * 0.95, p.y, p.z);
        capsule(q, a, b, 56.0, 60.0)
    };
    let shoulders = ellipsoid(p, Vec3::new(0.0, -206.0, -22.0), Vec3::new(112.0, 44.0, 68.0));
    let mut body = smin(neck, shoulders, 30.0);
    // The larynx: a small bump on the front of the neck.
    body = smin(body, ellipsoid(p, Vec3::new(0.0, -112.0, 44.0), Vec3::new(12.0, 16.0, 9.0)), 10.0);
    d = smin(d, body, 24.0);
    d = smax(d, BOTTOM_MM - p.y, 6.0);
    // Keep the field inside the box the mesher samples.
    d = smax(d, p.x - (BOUNDS_MM.1.x - 4.0), 2.0);

    Parts { surface: d, ear: ear_d, nose, lips, eyelid, neck: body }
}

/// The head's distance at `p` (mm).
pub fn distance(p: Vec3) -> f32 {
    parts(p).surface
}

/// The field's unit gradient at `p` (central differences over `h` mm): the outward normal.
pub fn normal(p: Vec3, h: f32) -> Vec3 {
    let dx = distance(p + Vec3::X * h) - distance(p - Vec3::X * h);
    let dy = distance(p + Vec3::Y * h) - distance(p - Vec3::Y * h);
    let dz = distance(p + Vec3::Z * h) - distance(p - Vec3::Z * h);
    Vec3::new(dx, dy, dz).try_normalize().unwrap_or(Vec3::Z)
}
