//! The checks of a scene's values that need no file: [`Quality::validate`] and
//! [`Scene::validate`]. The scene-file loader runs the same checks on what a file says
//! (with the few only a file has, [`crate::scene::SceneFile::validate`]) and reports every
//! [`Problem`] at once, each with its line; a renderer can run them on a scene built in code.

use std::fmt;
use std::path::Path;

use glam::Vec3;

use crate::error::Error;
use crate::scene::format::file::MAX_SIZE;
use crate::scene::quality::Quality;
use crate::scene::{Material, Scene, MAX_LIGHTS};

/// Most blur passes a scene may ask for.
pub const MAX_BLUR_PASSES: u32 = 16;

/// Largest PCF grid side (`quality.pcf_grid`).
pub const MAX_PCF_GRID: u32 = 8;

/// One thing wrong with a scene: which key, what is wrong and what is allowed, and, when
/// it came from a file, where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// The key as a path: `mm_per_unit`, `quality.light_map`, `light[1].direction`, or a
    /// table (`light[1]`) when the problem is with the whole entry.
    pub key: String,
    /// What is wrong and what is allowed, naming the key.
    pub message: String,
    /// 1-based line and column in the scene file, when it came from one.
    pub at: Option<(usize, usize)>,
}

impl Problem {
    /// A problem with `key`, not yet placed in a file.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Problem {
        Problem { key: key.into(), message: message.into(), at: None }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((line, col)) => write!(f, "line {line}, column {col}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// Every problem as one message: the problem itself when there is one, else a count and
/// one problem a line.
pub fn format_problems(problems: &[Problem]) -> String {
    match problems {
        [one] => one.to_string(),
        all => {
            let mut s = format!("{} problems:", all.len());
            for p in all {
                s.push_str("\n  ");
                s.push_str(&p.to_string());
            }
            s
        }
    }
}

/// The loader's error for a file with problems: it names the file and lists them all.
pub fn problems_error(path: &Path, problems: &[Problem]) -> Error {
    Error::asset(path, format_problems(problems))
}

impl Quality {
    /// Every problem with these settings: sizes within 1..=[`MAX_SIZE`], `blur_taps`
    /// within 1..=[`crate::shader_constants::MAX_TAPS`], `pcf_grid` within 1..=8, at most 16 blur
    /// passes, finite `pcf_radius` and `cull_margin` (>= 0). Empty when they are usable.
    /// Keys are named `quality.*`.
    pub fn validate(&self) -> Vec<Problem> {
        let mut p = vec![];
        in_range("quality.light_map", self.light_map, 1, MAX_SIZE, &mut p);
        in_range("quality.shadow_map", self.shadow_map, 1, MAX_SIZE, &mut p);
        in_range("quality.blur_taps", self.blur_taps, 1, crate::shader_constants::MAX_TAPS as u32, &mut p);
        in_range("quality.blur_passes", self.blur_passes, 0, MAX_BLUR_PASSES, &mut p);
        in_range("quality.pcf_grid", self.pcf_grid, 1, MAX_PCF_GRID, &mut p);
        non_negative("quality.pcf_radius", self.pcf_radius, &mut p);
        non_negative("quality.shadow_normal_offset", self.shadow_normal_offset, &mut p);
        non_negative("quality.shadow_footprint", self.shadow_footprint, &mut p);
        if self.shadow_footprint > 4.0 {
            p.push(Problem::new(
                "quality.shadow_footprint",
                format!("quality.shadow_footprint = {} is past 4 (four texels' footprints)", self.shadow_footprint),
            ));
        }
        non_negative("quality.cull_margin", self.cull_margin, &mut p);
        in_range("quality.screen_taps", self.screen_taps, 3, crate::shader_constants::MAX_SCREEN_TAPS as u32, &mut p);
        if self.screen_taps % 2 == 0 {
            p.push(Problem::new(
                "quality.screen_taps",
                format!(
                    "quality.screen_taps = {} is even: the kernel is the centre and as many taps on either side",
                    self.screen_taps
                ),
            ));
        }
        p
    }
}

impl Material {
    /// Every problem with the material's values: a finite, non-negative `max_radius_mm` and
    /// exponent range. Keys are named `material.*`. `Renderer::set_material` runs it.
    pub fn validate(&self) -> Vec<Problem> {
        let mut p = vec![];
        material(self.max_radius_mm, self.exponent_range, &mut p);
        p
    }
}

impl Scene {
    /// Every problem with the scene's values, without a device: [`Quality::validate`], the
    /// output size, a positive `mm_per_unit`, the material's radius and exponent range, at
    /// most [`MAX_LIGHTS`] lights of finite, non-negative radiance, translucent casters of
    /// opacity 0..=1 and a finite, non-negative colour. Empty when the scene is usable.
    /// Keys are named as in a scene file (`quality.light_map`, `light[1]`).
    pub fn validate(&self) -> Vec<Problem> {
        let mut p = self.quality.validate();
        output(self.output[0], self.output[1], &mut p);
        positive("mm_per_unit", self.mm_per_unit, &mut p);
        p.extend(self.material.validate());
        light_count(self.lights.len(), &mut p);
        for (i, l) in self.lights.iter().enumerate() {
            radiance(i, l.radiance, &mut p);
        }
        for (i, t) in self.translucent.iter().enumerate() {
            translucent(i, t.color, t.opacity, &mut p);
        }
        p
    }
}

/// `key = v` within `lo..=hi`.
pub(crate) fn in_range(key: &str, v: u32, lo: u32, hi: u32, p: &mut Vec<Problem>) {
    if !(lo..=hi).contains(&v) {
        p.push(Problem::new(key, format!("{key} = {v} is outside {lo}..={hi}")));
    }
}

/// Finite and > 0.
pub(crate) fn positive(key: &str, v: f32, p: &mut Vec<Problem>) {
    if !(v.is_finite() && v > 0.0) {
        p.push(Problem::new(key, format!("{key} = {v} must be positive")));
    }
}

/// Finite and >= 0.
pub(crate) fn non_negative(key: &str, v: f32, p: &mut Vec<Problem>) {
    if !(v.is_finite() && v >= 0.0) {
        p.push(Problem::new(key, format!("{key} = {v} must be >= 0")));
    }
}

/// The output's width and height.
pub(crate) fn output(width: u32, height: u32, p: &mut Vec<Problem>) {
    in_range("output.width", width, 1, MAX_SIZE, p);
    in_range("output.height", height, 1, MAX_SIZE, p);
}

/// The material's scalars that have a range.
pub(crate) fn material(max_radius_mm: f32, exponent_range: [f32; 2], p: &mut Vec<Problem>) {
    non_negative("material.max_radius_mm", max_radius_mm, p);
    if exponent_range.iter().any(|e| !e.is_finite() || *e < 0.0) {
        p.push(Problem::new(
            "material.exponent_range",
            format!("material.exponent_range = {exponent_range:?} must be finite and >= 0"),
        ));
    }
}

/// At most [`MAX_LIGHTS`]; the problem names the first light too many.
pub(crate) fn light_count(n: usize, p: &mut Vec<Problem>) {
    if n > MAX_LIGHTS {
        p.push(Problem::new(format!("light[{MAX_LIGHTS}]"), format!("{n} lights; at most {MAX_LIGHTS}")));
    }
}

/// Light `i`'s colour × intensity. The key is formatted only for a problem: the renderer
/// runs these checks every frame.
pub(crate) fn radiance(i: usize, c: Vec3, p: &mut Vec<Problem>) {
    if !c.is_finite() || c.min_element() < 0.0 {
        let key = format!("light[{i}]");
        p.push(Problem::new(&key, format!("{key}: colour x intensity = {:?} must be finite and >= 0", c.to_array())));
    }
}

/// A translucent caster's colour and opacity.
pub(crate) fn translucent(i: usize, color: Vec3, opacity: f32, p: &mut Vec<Problem>) {
    if !(0.0..=1.0).contains(&opacity) {
        let key = format!("translucent[{i}].opacity");
        p.push(Problem::new(&key, format!("{key} = {opacity} is outside 0..=1")));
    }
    if !color.is_finite() || color.min_element() < 0.0 {
        let key = format!("translucent[{i}].color");
        p.push(Problem::new(&key, format!("{key} = {:?} must be finite and >= 0", color.to_array())));
    }
}
