//! The frame plan: which passes and shader variants a frame needs, decided from the scene
//! and the camera before recording. What the plan skips changes nothing in the image
//! (tests/plan.rs proves each rule against a forced full pipeline).

use glam::{Mat4, Vec3, Vec4};

use super::uniforms::{FrameUniforms, View};
use crate::passes::final_pass::FinalVariant;
use crate::passes::texture_lighting::LightingVariant;
use crate::scene::{Light, LightKind, Scene};

/// What one frame runs, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    /// Render the key light's shadow map.
    pub shadow: bool,
    /// Add translucent casters into the translucent shadow buffer.
    pub translucent_shadow: bool,
    /// Re-render the texture-space light map.
    pub lighting: bool,
    /// Draw the early-Z culling depth with the light map: the camera or the culling tests
    /// changed since it was drawn (a moving light under a still camera keeps it).
    pub cull_depth: bool,
    /// Draw the UV-stretch map (the blur's texel size) and the surface maps the lighting
    /// pass lights (position and normal per texel), which depend only on the mesh and the
    /// light-map size: the first relit frame after the targets were made.
    pub stretch: bool,
    /// How the light map is blurred this frame.
    pub blur: BlurPath,
    /// What the texture-space lighting and the Poisson blur skip this frame.
    pub texture_skip: TextureSkip,
    /// Screen-space diffusion (`quality.diffusion = "screen"`): the light map is not
    /// blurred; the final pass writes the G-buffer, two separable 1-D passes blur the
    /// irradiance on the skin's pixels and a composite adds the specular. Runs every frame
    /// that draws (it depends on the camera), whether or not the light map is reused.
    pub screen: bool,
    /// Draw the mesh in the final pass (false: the mesh is out of view; only the clear).
    pub draw: bool,
    /// Draw the mesh's depth before the final pass shades it, and shade with an EQUAL
    /// test: each covered pixel is shaded once, however many of the mesh's triangles
    /// cover it ([`crate::FrameOptions::depth_prepass`]; not the screen-space G-buffer).
    pub depth_prepass: bool,
    /// Lighting-pass shader variant.
    pub lighting_variant: LightingVariant,
    /// Final-pass shader variant.
    pub final_variant: FinalVariant,
    /// One line per decision, for `dermis render --plan` and engines' overlays.
    pub reasons: Vec<String>,
}

/// Which light-map texels the texture-space lighting and the Poisson blur skip (early-Z,
/// against a depth in texture space). Skipped texels hold `OUTSIDE`, as the gutter does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextureSkip {
    /// None: the dilation blurs the gutter (the slides' rule, or a plain blur, whose gutter
    /// the final pass reads beside seams), and the blur is not culled.
    Nothing,
    /// The gutter outside the mesh, against the coverage depth the UV-stretch pass draws.
    Gutter,
    /// What the camera will not use, within the culling margin, against the culling depth
    /// (and the gutter too, unless the dilation blurs it).
    Culled,
}

impl TextureSkip {
    /// What a frame whose blur is `culled` (or not) skips under `dilate`.
    pub fn new(culled: bool, dilate: crate::scene::DilateMode) -> Self {
        match (culled, dilate.blurs_gutter()) {
            (true, _) => TextureSkip::Culled,
            (false, false) => TextureSkip::Gutter,
            (false, true) => TextureSkip::Nothing,
        }
    }
}

/// How a frame blurs its light map: decided once, in the plan, and read by whoever records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlurPath {
    /// No blur: the final pass reads the light map as lit (blur off, zero kernel, or a
    /// reused blurred map).
    None,
    /// The paper's Poisson-disc blur: ping-pong passes over light maps A and B.
    Poisson {
        /// Passes to run (at least 1).
        passes: u32,
        /// Early-Z cull them (the scene asks for culling, and the blurred map need not
        /// serve later camera moves).
        culled: bool,
    },
    /// The peer, d'Eon's separable sum of Gaussians: reads A, writes its own images; never
    /// culled.
    SumOfGaussians,
}

impl BlurPath {
    /// Whether the blur is early-Z culled.
    pub fn culled(self) -> bool {
        matches!(self, BlurPath::Poisson { culled: true, .. })
    }

    /// The path a scene's kernel takes with `passes` passes (0: none), culled or not.
    fn new(scene: &Scene, passes: u32, culled: bool) -> BlurPath {
        match (passes, scene.quality.kernel) {
            (0, _) => BlurPath::None,
            (_, crate::scene::KernelKind::Sog) => BlurPath::SumOfGaussians,
            (passes, _) => BlurPath::Poisson { passes, culled },
        }
    }
}

impl FramePlan {
    /// Blur passes over the light map (the peer's whole separable blur counts as one).
    pub fn blur_passes(&self) -> u32 {
        match self.blur {
            BlurPath::None => 0,
            BlurPath::Poisson { passes, .. } => passes,
            BlurPath::SumOfGaussians => 1,
        }
    }

    /// Whether this frame's blur is early-Z culled.
    pub fn cull_blur(&self) -> bool {
        self.blur.culled()
    }
}

impl std::fmt::Display for FramePlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let on = |b: bool| if b { "run" } else { "skip" };
        writeln!(f, "shadow pass:             {}", on(self.shadow))?;
        writeln!(f, "translucent shadow pass: {}", on(self.translucent_shadow))?;
        let skip = match self.texture_skip {
            TextureSkip::Nothing => "",
            TextureSkip::Gutter => " (the gutter skipped)",
            TextureSkip::Culled => " (early-Z culled with the blur)",
        };
        writeln!(f, "texture lighting pass:   {}{}", on(self.lighting), if self.lighting { skip } else { "" })?;
        writeln!(f, "culling depth:           {}", on(self.cull_depth))?;
        writeln!(f, "UV stretch pass:         {}", on(self.stretch))?;
        match self.blur {
            BlurPath::None => writeln!(f, "blur passes:             0")?,
            BlurPath::Poisson { passes, culled } => writeln!(
                f,
                "blur passes:             {passes}{}",
                match (culled, self.texture_skip) {
                    (true, _) => " (early-Z culled)",
                    (false, TextureSkip::Gutter) => " (the gutter skipped)",
                    _ => "",
                }
            )?,
            BlurPath::SumOfGaussians => writeln!(f, "blur passes:             sum of Gaussians (the peer)")?,
        }
        if self.screen {
            writeln!(f, "screen-space diffusion:  G-buffer, 2 separable passes on the skin's pixels, composite")?;
        }
        writeln!(
            f,
            "final pass:              {}",
            match (self.draw, self.depth_prepass) {
                (false, _) => "clear only",
                (true, true) => "draw (depth pre-pass, each pixel shaded once)",
                (true, false) => "draw",
            }
        )?;
        writeln!(
            f,
            "variants:                lighting(translucent_shadow={}, transmittance={}) final(specular={}, rim={})",
            self.lighting_variant.translucent_shadow,
            self.lighting_variant.transmittance,
            self.final_variant.specular,
            self.final_variant.rim
        )?;
        for r in &self.reasons {
            writeln!(f, "  - {r}")?;
        }
        Ok(())
    }
}

/// What the light map depends on: when it is unchanged since the last frame, the light
/// map is reused. The camera is kept apart: it matters only through early-Z culling.
#[derive(Clone, Debug, PartialEq)]
pub struct LightMapKey {
    lights: Vec<Light>,
    quality: crate::scene::Quality,
    material: [f32; 2],
    translucent: Vec<(Vec3, f32, usize)>,
    variant: LightingVariant,
    mm_per_unit: f32,
}

impl LightMapKey {
    /// The key of `scene`'s light map under `variant`.
    pub fn new(scene: &Scene, variant: LightingVariant) -> Self {
        LightMapKey {
            lights: scene.lights.clone(),
            quality: scene.quality,
            material: [scene.material.max_radius_mm, scene.material.transmittance],
            translucent: scene.translucent.iter().map(|t| (t.color, t.opacity, t.mesh.vertices.len())).collect(),
            variant,
            mm_per_unit: scene.mm_per_unit,
        }
    }
}

/// What the renderer remembers of the previous frame for the plan.
#[derive(Clone, Debug, Default)]
pub struct PlanState {
    /// The light map's key and the camera of the last frame that rendered it, if its
    /// result is still in the targets.
    pub last: Option<(LightMapKey, View)>,
    /// Whether that frame blurred the whole light map (no early-Z culling), so that the
    /// blurred map serves any camera.
    pub complete: bool,
    /// Whether the UV-stretch and surface maps hold this mesh's at the targets' light-map size.
    pub stretch: bool,
    /// What the culling depth in the targets was drawn with, if it holds this mesh's.
    pub cull_depth: Option<CullDepthKey>,
}

/// What the early-Z culling depth depends on besides the mesh and the light-map size (a
/// change of either resets the [`PlanState`]): the bits of every frame uniform
/// `texlight.vert` reads (camera, view-projection, culling tests and margins) and the clear
/// of the texels no triangle covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CullDepthKey(Vec<u32>);

impl CullDepthKey {
    /// The key of a frame with uniforms `u`; `gutter_runs_blur` as the lighting pass's;
    /// `culling`: the scene culls, so the blur's culling depth is drawn too.
    pub fn new(u: &FrameUniforms, gutter_runs_blur: bool, culling: bool) -> Self {
        let mut v: Vec<u32> = u.view_proj.iter().flatten().map(|x| x.to_bits()).collect();
        v.extend(u.camera_pos.iter().chain(&u.cull).chain(&u.cull_margin).map(|x| x.to_bits()));
        v.push(gutter_runs_blur as u32);
        v.push(culling as u32);
        CullDepthKey(v)
    }

    /// Whether the blur's culling depth was drawn with this key (the scene culled).
    pub fn culling(&self) -> bool {
        self.0.last() == Some(&1)
    }
}

/// The six planes (normal · p + d >= 0 inside) of a projection × view matrix, Vulkan depth.
fn frustum_planes(m: Mat4) -> [Vec4; 6] {
    let r = [m.row(0), m.row(1), m.row(2), m.row(3)];
    [r[3] + r[0], r[3] - r[0], r[3] + r[1], r[3] - r[1], r[2], r[3] - r[2]]
}

/// True when the sphere (c, radius) is entirely outside the frustum of `view_proj`.
pub fn sphere_outside(view_proj: Mat4, c: Vec3, radius: f32) -> bool {
    frustum_planes(view_proj).iter().any(|p| {
        let n = p.truncate();
        let len = n.length().max(1e-30);
        (n.dot(c) + p.w) / len < -radius
    })
}

/// True when no point of the sphere (c, r) can see light `l` from behind relative to the
/// eye, i.e. dot(−L, V) <= 0 everywhere on it: no rim light can appear.
pub fn never_backlit(l: &Light, eye: Vec3, c: Vec3, r: f32) -> bool {
    match l.kind {
        // dot(L, eye − p) >= 0 for all p = c + r·u  ⟺  dot(L, eye − c) >= r.
        LightKind::Directional { to_light } => to_light.dot(eye - c) >= r,
        // (a − r·u)·(b − r·u) >= a·b − r|a + b| + r² >= 0 with a = light − c, b = eye − c.
        LightKind::Spot { position, .. } => {
            let (a, b) = (position - c, eye - c);
            a.dot(b) - r * (a + b).length() + r * r >= 0.0
        }
    }
}

/// True when the caster sphere (ct, rt) can shadow some point of the mesh sphere (c, r)
/// from light `l`: it lies, at least partly, between the light and the mesh.
pub fn caster_between(l: &Light, ct: Vec3, rt: f32, c: Vec3, r: f32) -> bool {
    let (dir, along_limit) = match l.kind {
        LightKind::Directional { to_light } => (to_light, f32::INFINITY),
        LightKind::Spot { position, .. } => ((position - c).normalize_or(Vec3::Y), (position - c).length() + rt),
    };
    let d = ct - c;
    let along = d.dot(dir);
    let perp = (d - dir * along).length();
    // Toward the light from the far side of the mesh, not beyond the light, and
    // overlapping the mesh's shadow cylinder (for a spot the shadow volume is a cone that
    // narrows toward the light, so the cylinder is conservative).
    along + rt > -r && along - rt < along_limit && perp < r + rt
}

/// Plans a frame of `scene`. `force_full` runs every pass and variant the renderer has.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    scene: &Scene,
    state: &PlanState,
    opts: &crate::FrameOptions,
    bound: (Vec3, f32),
    kernel_nonzero: bool,
    view: &View,
    cull_key: &CullDepthKey,
) -> FramePlan {
    let (requested, force_full) = (opts.variant, opts.force_full);
    let (c, r) = bound;
    let key = scene.key_light();
    let mut reasons = vec![];
    let screen_mode = scene.quality.diffusion == crate::scene::Diffusion::Screen;
    if force_full {
        let blur = if screen_mode {
            BlurPath::None
        } else {
            BlurPath::new(scene, scene.quality.blur_passes, scene.quality.culling)
        };
        let screen = screen_mode && scene.quality.blur_passes > 0;
        return FramePlan {
            shadow: true,
            translucent_shadow: !scene.translucent.is_empty(),
            lighting: true,
            cull_depth: true,
            stretch: true,
            blur,
            texture_skip: TextureSkip::new(blur.culled(), scene.quality.dilate),
            screen,
            draw: true,
            depth_prepass: opts.depth_prepass && !screen,
            lighting_variant: LightingVariant {
                translucent_shadow: !scene.translucent.is_empty(),
                transmittance: true,
                pcf_grid: scene.quality.pcf_grid.clamp(1, 8),
                spot_lights: true,
                lights: scene.lights.len().min(crate::scene::MAX_LIGHTS) as u32,
            },
            final_variant: FinalVariant { rim: requested.rim, ..requested },
            reasons: vec!["forced: every pass and variant".into()],
        };
    }
    let draw = !sphere_outside(view.view_proj, c, r);
    if !draw {
        reasons.push("the mesh is outside the view frustum (or behind the camera): nothing but the clear".into());
        return FramePlan {
            shadow: false,
            translucent_shadow: false,
            lighting: false,
            cull_depth: false,
            stretch: false,
            blur: BlurPath::None,
            texture_skip: TextureSkip::new(false, scene.quality.dilate),
            screen: false,
            draw: false,
            depth_prepass: false,
            lighting_variant: LightingVariant::default(),
            final_variant: requested,
            reasons,
        };
    }
    let eye = view.eye;
    let backlit = scene.lights.iter().any(|l| !never_backlit(l, eye, c, r));
    let rim = requested.rim && scene.material.rim > 0.0 && backlit;
    if requested.rim && !rim {
        reasons.push(
            if scene.material.rim <= 0.0 {
                "rim light off: rim scale is 0"
            } else {
                "rim light off: no light is behind the object"
            }
            .into(),
        );
    }
    let key_light = key.map(|k| scene.lights[k]);
    let shadow = key_light.is_some();
    if !shadow {
        reasons.push("no shadow-casting light: no shadow pass".into());
    }
    let translucent = match key_light {
        Some(l) => scene.translucent.iter().any(|t| {
            let (ct, rt) = t.mesh.bounding_sphere();
            caster_between(&l, ct, rt, c, r)
        }),
        None => false,
    };
    if !scene.translucent.is_empty() && !translucent {
        reasons
            .push("no translucent caster lies between the key light and the mesh: no translucent shadow pass".into());
    } else if scene.translucent.is_empty() {
        reasons.push("no translucent casters: no translucent shadow pass or lookup".into());
    }
    // Transmittance cannot be ruled out by where the light is: a light from the side lights
    // the far side of an ear through it, and the camera sees that side. It is off only when
    // the scene turns it off or there is no key light (it reads the key light's shadow map).
    let transmittance = shadow && scene.material.transmittance > 0.0;
    if !transmittance {
        reasons.push(
            if shadow {
                "transmittance off: the scene's transmittance is 0"
            } else {
                "transmittance off: no key light"
            }
            .into(),
        );
    }
    let blur_passes = if scene.quality.blur_passes == 0 {
        reasons.push("blur disabled: the final pass reads the light map".into());
        0
    } else if !kernel_nonzero || scene.material.max_radius_mm <= 0.0 {
        reasons.push("the kernel-size map is zero everywhere: no blur passes".into());
        0
    } else {
        scene.quality.blur_passes
    };
    // Screen-space diffusion blurs the image, not the light map.
    let screen = screen_mode && blur_passes > 0;
    let blur_passes = if screen {
        reasons.push(
            "screen-space diffusion: the light map is not blurred; the final pass writes the irradiance, specular \
             and depth, two 1-D passes blur the skin's pixels, a composite adds the specular"
                .into(),
        );
        0
    } else {
        blur_passes
    };
    let lighting_variant = LightingVariant {
        translucent_shadow: translucent,
        transmittance,
        pcf_grid: scene.quality.pcf_grid.clamp(1, 8),
        spot_lights: scene.lights.iter().any(|l| matches!(l.kind, LightKind::Spot { .. })),
        lights: scene.lights.len().min(crate::scene::MAX_LIGHTS) as u32,
    };
    let key_now = LightMapKey::new(scene, lighting_variant);
    let culling = BlurPath::new(scene, blur_passes, scene.quality.culling).culled();
    let (mut lighting, mut shadow_run, mut blur, mut cull_blur) = (true, shadow, blur_passes, culling);
    if let Some((last_key, last_cam)) = &state.last {
        if *last_key == key_now {
            if last_cam == view || !culling || state.complete {
                reasons.push(if last_cam == view {
                    "nothing the light map depends on changed: reuse last frame's blurred light map".into()
                } else if !culling {
                    "only the camera moved and the blur is not culled: reuse last frame's blurred light map".into()
                } else {
                    "only the camera moved, and last frame blurred the whole map: reuse it".into()
                });
                lighting = false;
                shadow_run = false;
                blur = 0;
            } else {
                // A culled blur skipped texels the new view may see. One unculled blur
                // serves every later camera move, which then costs only the final pass;
                // culling pays off when the light map changes every frame (moving lights).
                reasons.push(
                    "only the camera moved, after a culled blur: reuse the shadow map, relight and blur the whole map \
                     once (unculled); later camera moves reuse it"
                        .into(),
                );
                shadow_run = false;
                cull_blur = false;
            }
        }
    }
    if lighting && !state.stretch {
        reasons.push(
            "the UV-stretch and surface maps are not drawn yet for this mesh and light-map size: draw them once".into(),
        );
    }
    let cull_depth = lighting && state.cull_depth.as_ref() != Some(cull_key);
    if lighting && !cull_depth {
        reasons.push("the camera and the culling tests are as when the culling depth was drawn: keep it".into());
    }
    let blur_path = BlurPath::new(scene, blur, cull_blur);
    FramePlan {
        shadow: shadow_run,
        translucent_shadow: shadow_run && translucent,
        lighting,
        cull_depth,
        stretch: lighting && !state.stretch,
        blur: blur_path,
        texture_skip: TextureSkip::new(blur_path.culled(), scene.quality.dilate),
        screen,
        draw: true,
        depth_prepass: opts.depth_prepass && !screen,
        lighting_variant,
        final_variant: FinalVariant { rim, ..requested },
        reasons,
    }
}
