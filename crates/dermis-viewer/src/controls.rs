//! The viewer's state and controls, with no window: what each key and drag does to the
//! scene and the frame options. Kept apart from the window so that it is unit-tested and so
//! that `--keys` replays keys through the same path as a keyboard.

use glam::Vec3;

use dermis::passes::final_pass::FinalVariant;
use dermis::renderer::{FrameOptions, MapView};
use dermis::scene::{Camera, Diffusion, DilateMode, LightKind, Quality, Scene, Translucent};

/// An effect the viewer can switch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Effect {
    /// Shadows of every light (off: no shadow map; no transmittance either, as it reads it).
    Shadows,
    /// Coloured shadows of the translucent casters.
    TranslucentShadow,
    /// The subsurface blur.
    Blur,
    /// Dilation at UV seams: coverage → slides → off → coverage.
    Dilate,
    /// Early-Z culling of the blur.
    Culling,
    /// Bump-mapped specular.
    Specular,
    /// The rim light.
    RimLight,
    /// Light transmitted through thin parts.
    Transmittance,
}

impl Effect {
    /// In key order (keys 1–8).
    pub const ALL: [Effect; 8] = [
        Effect::Shadows,
        Effect::TranslucentShadow,
        Effect::Blur,
        Effect::Dilate,
        Effect::Culling,
        Effect::Specular,
        Effect::RimLight,
        Effect::Transmittance,
    ];

    /// The paper's name for it.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Shadows => "shadows",
            Effect::TranslucentShadow => "translucent_shadow",
            Effect::Blur => "blur",
            Effect::Dilate => "dilate",
            Effect::Culling => "early-Z",
            Effect::Specular => "specular",
            Effect::RimLight => "rim_light",
            Effect::Transmittance => "transmittance",
        }
    }
}

/// Something the user asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Switch an effect.
    Toggle(Effect),
    /// Next quality preset: the scene's own, fast, default, high.
    CyclePreset,
    /// Texture-space diffusion ↔ screen-space diffusion.
    ToggleDiffusion,
    /// Next full-screen map (final image, then each [`MapView`]).
    CycleMap,
    /// Rotate the key light around the head (radians of azimuth and elevation).
    MoveLight(f32, f32),
    /// Orbit the camera (radians of yaw and pitch).
    Orbit(f32, f32),
    /// Multiply the camera's distance.
    Zoom(f32),
    /// Spin the camera by itself.
    AutoOrbit,
    /// Turn the key light around the head by itself (every frame then relights and blurs).
    AutoLight,
    /// Show or hide the text.
    Hud,
    /// Write a PNG of the next frame.
    Screenshot,
    /// Back to the scene's camera, light and settings.
    Reset,
    /// Close the viewer.
    Quit,
}

/// Radians a light key turns the light.
const LIGHT_STEP: f32 = 0.15;

impl Action {
    /// The action of a key, by name: `1`–`8`, a letter, or `left`, `right`, `up`, `down`,
    /// `space`, `escape`, `f12`. `None` for keys that do nothing.
    pub fn from_key(key: &str) -> Option<Action> {
        let k = key.to_ascii_lowercase();
        Some(match k.as_str() {
            "1" | "2" | "3" | "4" | "5" | "6" | "7" | "8" => {
                Action::Toggle(Effect::ALL[k.parse::<usize>().expect("a digit") - 1])
            }
            "p" => Action::CyclePreset,
            "d" => Action::ToggleDiffusion,
            "m" | "tab" => Action::CycleMap,
            "left" => Action::MoveLight(-LIGHT_STEP, 0.0),
            "right" => Action::MoveLight(LIGHT_STEP, 0.0),
            "up" => Action::MoveLight(0.0, LIGHT_STEP),
            "down" => Action::MoveLight(0.0, -LIGHT_STEP),
            "+" | "=" => Action::Zoom(1.0 / 1.15),
            "-" => Action::Zoom(1.15),
            "o" | "space" => Action::AutoOrbit,
            "l" => Action::AutoLight,
            "h" => Action::Hud,
            "f12" | "c" => Action::Screenshot,
            "r" => Action::Reset,
            "q" | "escape" => Action::Quit,
            _ => return None,
        })
    }
}

/// The quality presets in cycling order; `None` is the scene's own settings.
pub const PRESETS: [Option<&str>; 4] = [None, Some("fast"), Some("default"), Some("high")];

/// Which effects are on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Toggles {
    /// Shadows.
    pub shadows: bool,
    /// Translucent shadows.
    pub translucent_shadow: bool,
    /// The blur.
    pub blur: bool,
    /// Dilation mode.
    pub dilate: DilateMode,
    /// Early-Z culling.
    pub culling: bool,
    /// Specular.
    pub specular: bool,
    /// Rim light.
    pub rim: bool,
    /// Transmittance.
    pub transmittance: bool,
    /// Screen-space diffusion instead of texture space (key `D`).
    pub screen: bool,
}

impl Toggles {
    /// Whether `e` is on (dilation: any mode but off).
    pub fn is_on(&self, e: Effect) -> bool {
        match e {
            Effect::Shadows => self.shadows,
            Effect::TranslucentShadow => self.translucent_shadow,
            Effect::Blur => self.blur,
            Effect::Dilate => self.dilate != DilateMode::Off,
            Effect::Culling => self.culling,
            Effect::Specular => self.specular,
            Effect::RimLight => self.rim,
            Effect::Transmittance => self.transmittance,
        }
    }
}

/// The viewer's state: the scene as the user has changed it.
pub struct ViewState {
    /// The scene as it is now; the renderer reads it every frame.
    pub scene: Scene,
    /// The effects.
    pub toggles: Toggles,
    /// Index into [`PRESETS`].
    pub preset: usize,
    /// The full-screen map (`None`: the final image).
    pub map: Option<MapView>,
    /// Camera spinning by itself, radians per frame.
    pub auto_orbit: Option<f32>,
    /// Key light turning by itself, radians per frame.
    pub auto_light: Option<f32>,
    /// Text on screen.
    pub hud: bool,
    original: Scene,
    /// The translucent casters while their shadows are off.
    casters_off: Vec<Translucent>,
    key: Option<usize>,
    centre: Vec3,
    radius: f32,
}

/// (azimuth about +Y from +Z, elevation) of a direction.
fn angles(d: Vec3) -> (f32, f32) {
    let d = d.try_normalize().unwrap_or(Vec3::Z);
    (d.x.atan2(d.z), d.y.clamp(-1.0, 1.0).asin())
}

fn direction(az: f32, el: f32) -> Vec3 {
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

impl ViewState {
    /// The viewer's state for `scene`, every effect as the scene has it.
    pub fn new(scene: Scene) -> Self {
        let (centre, radius) = scene.mesh.bounding_sphere();
        let key = scene.key_light().or(if scene.lights.is_empty() { None } else { Some(0) });
        let q = scene.quality;
        ViewState {
            toggles: Toggles {
                shadows: true,
                translucent_shadow: true,
                blur: q.blur_passes > 0,
                dilate: q.dilate,
                culling: q.culling,
                specular: true,
                rim: true,
                transmittance: scene.material.transmittance > 0.0,
                screen: q.diffusion == Diffusion::Screen,
            },
            preset: 0,
            map: None,
            auto_orbit: None,
            auto_light: None,
            hud: true,
            original: scene.clone(),
            casters_off: vec![],
            key,
            centre,
            radius,
            scene,
        }
    }

    /// The name of the preset in use.
    pub fn preset_name(&self) -> &'static str {
        PRESETS[self.preset].unwrap_or("scene")
    }

    /// Applies `action`. Returns false for [`Action::Quit`] (and [`Action::Screenshot`],
    /// which the window handles), true otherwise.
    pub fn apply(&mut self, action: Action) -> bool {
        match action {
            Action::Toggle(e) => self.toggle(e),
            Action::CyclePreset => {
                self.preset = (self.preset + 1) % PRESETS.len();
                self.update_quality();
            }
            Action::ToggleDiffusion => {
                self.toggles.screen = !self.toggles.screen;
                self.update_quality();
            }
            Action::CycleMap => {
                self.map = match self.map {
                    None => Some(MapView::ALL[0]),
                    Some(m) => {
                        let i = MapView::ALL.iter().position(|x| *x == m).expect("listed");
                        MapView::ALL.get(i + 1).copied()
                    }
                };
            }
            Action::MoveLight(daz, del) => self.move_light(daz, del),
            Action::Orbit(dyaw, dpitch) => self.orbit(dyaw, dpitch, 1.0),
            Action::Zoom(f) => self.orbit(0.0, 0.0, f),
            Action::AutoOrbit => {
                self.auto_orbit = if self.auto_orbit.is_some() { None } else { Some(0.02) };
            }
            Action::AutoLight => {
                self.auto_light = if self.auto_light.is_some() { None } else { Some(0.03) };
            }
            Action::Hud => self.hud = !self.hud,
            Action::Reset => {
                let (hud, map) = (self.hud, self.map);
                *self = ViewState::new(self.original.clone());
                (self.hud, self.map) = (hud, map);
            }
            Action::Screenshot | Action::Quit => return false,
        }
        true
    }

    /// Advances what moves by itself (the auto-orbit), once per frame.
    pub fn tick(&mut self) {
        if let Some(rate) = self.auto_orbit {
            self.orbit(rate, 0.0, 1.0);
        }
        if let Some(rate) = self.auto_light {
            self.move_light(rate, 0.0);
        }
    }

    /// The frame options for the current toggles.
    pub fn options(&self) -> FrameOptions {
        FrameOptions {
            variant: FinalVariant { specular: self.toggles.specular, rim: self.toggles.rim, specular_only: false },
            ..FrameOptions::default()
        }
    }

    fn toggle(&mut self, e: Effect) {
        let t = &mut self.toggles;
        match e {
            Effect::Shadows => {
                t.shadows = !t.shadows;
                for (l, o) in self.scene.lights.iter_mut().zip(&self.original.lights) {
                    l.shadows = o.shadows && t.shadows;
                }
            }
            Effect::TranslucentShadow => {
                t.translucent_shadow = !t.translucent_shadow;
                std::mem::swap(&mut self.scene.translucent, &mut self.casters_off);
            }
            Effect::Blur => t.blur = !t.blur,
            Effect::Dilate => {
                t.dilate = match t.dilate {
                    DilateMode::Coverage => DilateMode::Slides,
                    DilateMode::Slides => DilateMode::Off,
                    DilateMode::Off => DilateMode::Coverage,
                }
            }
            Effect::Culling => t.culling = !t.culling,
            Effect::Specular => t.specular = !t.specular,
            Effect::RimLight => t.rim = !t.rim,
            Effect::Transmittance => {
                t.transmittance = !t.transmittance;
                let on = self.original.material.transmittance.max(1.0);
                self.scene.material.transmittance = if t.transmittance { on } else { 0.0 };
            }
        }
        self.update_quality();
    }

    /// The scene's quality: its own or a preset's, then the blur, dilation and culling toggles.
    fn update_quality(&mut self) {
        let base: Quality = self.original.quality;
        let mut q = match PRESETS[self.preset] {
            Some(name) => base.preset(name).expect("PRESETS are valid preset names"),
            None => base,
        };
        if !self.toggles.blur {
            q.blur_passes = 0;
        } else if q.blur_passes == 0 {
            q.blur_passes = 1;
        }
        q.dilate = self.toggles.dilate;
        q.culling = self.toggles.culling;
        q.diffusion = if self.toggles.screen { Diffusion::Screen } else { Diffusion::Texture };
        self.scene.quality = q;
    }

    fn move_light(&mut self, daz: f32, del: f32) {
        let Some(k) = self.key else { return };
        let l = &mut self.scene.lights[k];
        let limit = 1.45;
        match &mut l.kind {
            LightKind::Directional { to_light } => {
                let (az, el) = angles(*to_light);
                *to_light = direction(az + daz, (el + del).clamp(-limit, limit));
            }
            LightKind::Spot { position, axis, .. } => {
                let offset = *position - self.centre;
                let (az, el) = angles(offset);
                *position = self.centre + direction(az + daz, (el + del).clamp(-limit, limit)) * offset.length();
                *axis = (self.centre - *position).try_normalize().unwrap_or(Vec3::NEG_Z);
            }
        }
    }

    fn orbit(&mut self, dyaw: f32, dpitch: f32, zoom: f32) {
        let c: &mut Camera = &mut self.scene.camera;
        let offset = c.position - c.target;
        let (yaw, pitch) = angles(offset);
        // Never inside the head, never so far that the far plane cuts it.
        let min = self.radius * 1.2;
        let max = (c.far - self.radius * 1.1).max(min);
        let dist = (offset.length() * zoom).clamp(min, max);
        c.position = c.target + direction(yaw + dyaw, (pitch + dpitch).clamp(-1.5, 1.5)) * dist;
        // Keep the near plane in front of the head as the camera closes in.
        let centre_dist = (c.position - self.centre).length();
        c.near = c.near.min((centre_dist - self.radius * 1.05).max(centre_dist * 0.01));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> ViewState {
        ViewState::new(Scene::builtin_default().expect("built-in scene"))
    }

    #[test]
    fn every_number_key_toggles_its_effect_and_back() {
        for (i, e) in Effect::ALL.iter().enumerate() {
            let mut s = state();
            let before = s.toggles;
            let key = (i + 1).to_string();
            let a = Action::from_key(&key).expect("a number key");
            assert_eq!(a, Action::Toggle(*e));
            s.apply(a);
            assert_ne!(s.toggles, before, "{key} switches {}", e.name());
            // Dilation cycles through three modes (coverage, slides, off); the rest are on/off.
            let cycle = if *e == Effect::Dilate { 3 } else { 2 };
            for _ in 1..cycle {
                s.apply(a);
            }
            assert_eq!(s.toggles, before, "{key} pressed {cycle} times ({}) is back", e.name());
        }
        let mut s = state();
        for _ in 0..2 {
            s.apply(Action::Toggle(Effect::Dilate));
        }
        assert!(!s.toggles.is_on(Effect::Dilate), "the third dilation mode is off");
    }

    #[test]
    fn toggles_reach_the_scene_and_options() {
        let mut s = state();
        s.apply(Action::Toggle(Effect::Shadows));
        assert_eq!(s.scene.key_light(), None, "no light casts shadows");
        s.apply(Action::Toggle(Effect::Blur));
        assert_eq!(s.scene.quality.blur_passes, 0);
        s.apply(Action::Toggle(Effect::Culling));
        assert_ne!(s.scene.quality.culling, s.original.quality.culling);
        s.apply(Action::Toggle(Effect::Specular));
        s.apply(Action::Toggle(Effect::RimLight));
        assert!(!s.options().variant.specular && !s.options().variant.rim);
        s.apply(Action::Toggle(Effect::Transmittance));
        assert_eq!(s.scene.material.transmittance, 0.0);
        s.apply(Action::Toggle(Effect::Dilate));
        assert_eq!(s.scene.quality.dilate, DilateMode::Slides);
        s.apply(Action::Reset);
        assert_eq!(s.scene.quality, s.original.quality);
        assert_eq!(s.scene.lights, s.original.lights);
    }

    #[test]
    fn d_switches_the_diffusion_and_back() {
        let mut s = ViewState::new(Scene::builtin_default().unwrap());
        assert_eq!(s.scene.quality.diffusion, Diffusion::Texture);
        assert!(s.apply(Action::from_key("D").unwrap()));
        assert_eq!(s.scene.quality.diffusion, Diffusion::Screen);
        s.apply(Action::CyclePreset);
        assert_eq!(s.scene.quality.diffusion, Diffusion::Screen, "the mode survives a preset change");
        s.apply(Action::ToggleDiffusion);
        assert_eq!(s.scene.quality.diffusion, Diffusion::Texture);
    }

    #[test]
    fn presets_cycle_and_keep_the_toggles() {
        let mut s = state();
        s.apply(Action::Toggle(Effect::Culling));
        let culling = s.scene.quality.culling;
        let mut names = vec![];
        for _ in 0..PRESETS.len() {
            s.apply(Action::CyclePreset);
            names.push(s.preset_name());
            assert_eq!(s.scene.quality.culling, culling, "the culling toggle survives a preset change");
        }
        assert_eq!(names, ["fast", "default", "high", "scene"]);
        assert_eq!(s.scene.quality, Quality { culling, ..s.original.quality });
    }

    #[test]
    fn maps_cycle_through_every_view_and_back_to_the_image() {
        let mut s = state();
        let mut seen = vec![];
        for _ in 0..=MapView::ALL.len() {
            s.apply(Action::CycleMap);
            seen.push(s.map);
        }
        assert_eq!(seen.last(), Some(&None));
        assert_eq!(seen.len(), MapView::ALL.len() + 1);
    }

    #[test]
    fn orbit_and_zoom_keep_the_target_and_stay_outside_the_head() {
        let mut s = state();
        let target = s.scene.camera.target;
        let d0 = (s.scene.camera.position - target).length();
        s.apply(Action::Orbit(1.0, 0.3));
        assert!(((s.scene.camera.position - target).length() - d0).abs() < 1e-4 * d0);
        for _ in 0..100 {
            s.apply(Action::Zoom(0.5));
        }
        let d = (s.scene.camera.position - s.centre).length();
        assert!(d > s.radius, "zoomed in to {d}, radius {}", s.radius);
        assert!(s.scene.camera.near < d - s.radius, "near plane in front of the head");
        for _ in 0..100 {
            s.apply(Action::Zoom(2.0));
        }
        let far_point = (s.scene.camera.position - s.centre).length() + s.radius;
        assert!(far_point <= s.scene.camera.far + 1e-3, "the head stays inside the far plane");
        assert!(s.scene.camera.position.is_finite());
    }

    #[test]
    fn the_light_keys_turn_the_key_light_and_stop_at_the_poles() {
        let mut s = state();
        let k = s.key.expect("the default scene has a key light");
        let before = s.scene.lights[k].to_light(Vec3::ZERO);
        s.apply(Action::from_key("left").expect("a light key"));
        let after = s.scene.lights[k].to_light(Vec3::ZERO);
        assert!((before.y - after.y).abs() < 1e-5, "azimuth only");
        assert!(before.dot(after) < 0.999);
        for _ in 0..40 {
            s.apply(Action::from_key("up").expect("a light key"));
        }
        let up = s.scene.lights[k].to_light(Vec3::ZERO);
        assert!(up.is_normalized() && up.y < 1.0 && up.y > 0.99);
    }
}
