//! The speckle figure of a rendered image: how many skin pixels stand out from their
//! neighbourhood as isolated bright or dark dots and thin cracks, the artefacts a texel the
//! light map's charts barely cover, or a sliver of a chart, leaves in the image.
//!
//! A skin pixel is a **speckle** when its luma (of the encoded 8-bit image, as the eye sees
//! it) is more than [`THRESHOLD`] from the median of the (2 [`RADIUS`] + 1)² pixels around it.
//! A median follows straight edges (a pixel beside an edge has the median of its own side),
//! so shadows' edges, the eyebrows' border and the lips' outline are not counted; what it
//! does not follow is a dot, a line one or two pixels wide, or a corner. Only pixels whose
//! whole neighbourhood is skin are measured, so silhouettes (and the 2 px inside them) are
//! excluded. The figure is per 10 000 measured pixels; the map marks dark speckles blue and
//! bright ones red over the image in grey.
//!
//! A silhouette is not only the head's outline against the background: where the jaw passes
//! in front of the neck, or an ala in front of the lip, the surface turns away from the view
//! and the next pixel is of another surface further back. [`skin_mask`] finds those from
//! the depth buffer (a jump between neighbouring pixels of over [`JUMP_FOOTPRINTS`] pixel
//! footprints) and takes them out of the skin with the outline, so that the band of grazing
//! pixels along an occluding contour, one or two pixels of the surface seen edge-on, is not
//! counted as a crack.

/// Half the neighbourhood's side, pixels: 5 × 5.
pub const RADIUS: usize = 2;

/// How far from the neighbourhood's median a pixel's luma must be to count, of 1 (8-bit
/// luma: 0.1 = 25.5 / 255). Pores in the normal map's specular stay well below it.
pub const THRESHOLD: f64 = 0.1;

/// How far apart two neighbouring pixels' view depths must be to be a silhouette between
/// them, in pixel footprints (the width a pixel covers at that depth): a surface turned over
/// 86° from the view steps by 16 footprints a pixel, so a smooth surface is cut only in the
/// last pixel before its contour.
pub const JUMP_FOOTPRINTS: f32 = 16.0;

/// The pixels [`measure`] counts as skin, from a standard depth buffer (`w` × `h`, 0 at
/// `near`, 1 at `far` and where nothing was drawn) of a perspective camera with a vertical
/// field of view of `fov_deg`: every drawn pixel except those on either side of a
/// silhouette, a jump in view depth of over [`JUMP_FOOTPRINTS`] pixel footprints to a drawn
/// 4-neighbour.
pub fn skin_mask(depth: &[f32], w: usize, h: usize, near: f32, far: f32, fov_deg: f32) -> Vec<bool> {
    assert_eq!(depth.len(), w * h, "depth size");
    let drawn = |d: f32| d < 1.0;
    // Distance along the view axis: the inverse of d = far (z - near) / (z (far - near)).
    let z: Vec<f32> =
        depth.iter().map(|&d| if drawn(d) { near * far / (far - d * (far - near)) } else { f32::INFINITY }).collect();
    let footprint = 2.0 * (0.5 * fov_deg.to_radians()).tan() / h.max(1) as f32;
    let mut skin: Vec<bool> = depth.iter().map(|&d| drawn(d)).collect();
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            for n in [(i + 1 < w).then(|| k + 1), (j + 1 < h).then(|| k + w)].into_iter().flatten() {
                let (a, b) = (z[k], z[n]);
                // The outline (a drawn pixel beside the background) is measure's own to
                // exclude: it is not skin beside it either way.
                if a.is_finite() && b.is_finite() && (a - b).abs() > JUMP_FOOTPRINTS * footprint * a.min(b) {
                    skin[k] = false;
                    skin[n] = false;
                }
            }
        }
    }
    skin
}

/// What [`measure`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Speckles {
    /// Skin pixels whose whole neighbourhood is skin.
    pub measured: usize,
    /// Of them, darker than their neighbourhood's median by over the threshold.
    pub dark: usize,
    /// Brighter by over it.
    pub bright: usize,
}

impl Speckles {
    /// Speckles (dark and bright) per 10 000 measured pixels.
    pub fn per_10k(&self) -> f64 {
        1e4 * (self.dark + self.bright) as f64 / self.measured.max(1) as f64
    }
}

impl std::fmt::Display for Speckles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.1} speckles per 10 000 skin pixels ({} dark, {} bright of {} measured; luma over {} from the median of {}x{})",
            self.per_10k(),
            self.dark,
            self.bright,
            self.measured,
            THRESHOLD,
            2 * RADIUS + 1,
            2 * RADIUS + 1
        )
    }
}

/// Rec. 709 luma of an encoded RGB pixel, 0..1.
fn luma(p: &[u8]) -> f64 {
    (0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64) / 255.0
}

/// Measures `rgb` (`w` × `h`, `channels` bytes a pixel, RGB first) where `skin` is true.
/// Returns the figure and the map (RGB8): the image's luma in grey, dark speckles blue,
/// bright ones red, pixels not measured darkened.
pub fn measure(rgb: &[u8], channels: usize, skin: &[bool], w: usize, h: usize) -> (Speckles, Vec<u8>) {
    assert_eq!(rgb.len(), w * h * channels, "image size");
    assert_eq!(skin.len(), w * h, "mask size");
    let y: Vec<f64> = rgb.chunks_exact(channels).map(luma).collect();
    let mut s = Speckles { measured: 0, dark: 0, bright: 0 };
    let mut map = vec![0u8; w * h * 3];
    let r = RADIUS;
    let mut window = Vec::with_capacity((2 * r + 1) * (2 * r + 1));
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let g = (y[k] * 255.0) as u8;
            let inside = i >= r && j >= r && i + r < w && j + r < h && {
                (j - r..=j + r).all(|jj| (i - r..=i + r).all(|ii| skin[jj * w + ii]))
            };
            if !inside {
                map[k * 3..k * 3 + 3].fill(g / 3);
                continue;
            }
            window.clear();
            for jj in j - r..=j + r {
                window.extend_from_slice(&y[jj * w + i - r..=jj * w + i + r]);
            }
            let mid = window.len() / 2;
            let median = *window.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
            s.measured += 1;
            let d = y[k] - median;
            map[k * 3..k * 3 + 3].copy_from_slice(&if d < -THRESHOLD {
                s.dark += 1;
                [0, 60, 255]
            } else if d > THRESHOLD {
                s.bright += 1;
                [255, 40, 0]
            } else {
                [g, g, g]
            });
        }
    }
    (s, map)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded xorshift, 0..1.
    fn rng(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A 96² skin disc, shaded by a ramp with an edge through it and a little noise, and
    /// `dots` dots planted at seeded places inside it.
    fn image(dots: &[(usize, usize, u8)]) -> (Vec<u8>, Vec<bool>) {
        let (w, h) = (96usize, 96usize);
        let mut seed = 0x5eed_u64;
        let mut rgb = vec![0u8; w * h * 3];
        let mut skin = vec![false; w * h];
        for j in 0..h {
            for i in 0..w {
                let (x, y) = (i as f64 - 48.0, j as f64 - 48.0);
                if x * x + y * y > 44.0 * 44.0 {
                    continue; // off the skin: black
                }
                skin[j * w + i] = true;
                // A ramp, a step edge of 60/255 (a shadow's edge), noise of ±6/255.
                let v = 120.0 + i as f64 * 0.5 + if x > 0.3 * y { 60.0 } else { 0.0 } + (rng(&mut seed) - 0.5) * 12.0;
                rgb[(j * w + i) * 3..(j * w + i) * 3 + 3].fill(v as u8);
            }
        }
        for &(i, j, v) in dots {
            rgb[(j * w + i) * 3..(j * w + i) * 3 + 3].fill(v);
        }
        (rgb, skin)
    }

    #[test]
    fn counts_dots_not_edges_nor_silhouettes() {
        let (rgb, skin) = image(&[]);
        let (clean, _) = measure(&rgb, 3, &skin, 96, 96);
        assert!(clean.measured > 5000, "{clean}");
        assert_eq!(clean.dark + clean.bright, 0, "an edge, a ramp and noise counted: {clean}");
        // Three dark dots, two bright ones (each 9 px or more from the edge: beside it a dot
        // tips its neighbours' medians to the other side) and one on the silhouette.
        let dots = [(30, 40, 5), (58, 50, 10), (60, 30, 20), (40, 60, 255), (65, 70, 250), (48, 4, 0)];
        let (rgb, skin) = image(&dots);
        let (s, map) = measure(&rgb, 3, &skin, 96, 96);
        assert_eq!((s.dark, s.bright), (3, 2), "{s}");
        assert_eq!(s.measured, clean.measured);
        assert_eq!(&map[(40 * 96 + 30) * 3..(40 * 96 + 30) * 3 + 3], &[0, 60, 255]);
        assert!((s.per_10k() - 5e4 / s.measured as f64).abs() < 1e-9);
    }

    #[test]
    fn occluding_contours_are_cut_out_and_steep_slopes_kept() {
        // 64 x 64, fov 30 degrees, near 1, far 100. Depth 10 everywhere; the right half
        // a slope turned 80 degrees from the view (5.7 footprints a pixel), which stays
        // skin; a plate at depth 8 in front of it over rows 20..40, whose edges are cut.
        let (w, h, near, far, fov) = (64usize, 64usize, 1.0f32, 100.0f32, 30.0f32);
        let footprint = 2.0 * (15.0f32).to_radians().tan() / h as f32;
        let d_of = |z: f32| far * (z - near) / (z * (far - near));
        let mut depth = vec![0.0f32; w * h];
        for j in 0..h {
            for i in 0..w {
                let mut z = 10.0;
                if i >= 32 {
                    // Each pixel steps by tan 80 footprints (of its own depth, nearly).
                    z *= 1.0 + (i - 32) as f32 * footprint * 80f32.to_radians().tan();
                }
                if (20..40).contains(&j) && i < 48 {
                    z = 8.0;
                }
                depth[j * w + i] = d_of(z);
            }
        }
        depth[5 * w + 5] = 1.0; // one pixel of background
        let skin = skin_mask(&depth, w, h, near, far, fov);
        let at = |i: usize, j: usize| skin[j * w + i];
        assert!(at(10, 10) && at(50, 10) && at(40, 50), "a plane or a steep slope was cut");
        assert!(!at(10, 19) && !at(10, 20) && !at(10, 39) && !at(10, 40), "the plate's edge is skin");
        assert!(at(10, 30) && at(10, 18) && at(10, 41), "past the edge was cut");
        assert!(!at(47, 30) && !at(48, 30), "the plate's side edge over the slope is skin");
        assert!(!at(5, 5) && at(4, 5) && at(6, 5), "background: only the drawn pixels are skin");
    }

    #[test]
    fn a_crack_one_pixel_wide_counts() {
        let mut dots = vec![];
        // Along a row, 11 px or more from the edge.
        for i in 20..40 {
            dots.push((i, 60, 20));
        }
        let (rgb, skin) = image(&dots);
        let (s, _) = measure(&rgb, 3, &skin, 96, 96);
        assert_eq!((s.dark, s.bright), (20, 0), "{s}");
    }
}
