//! Recording a frame: sizes and per-slot data, the plan, the passes it asks for, and
//! what the next frame reuses.
use ash::vk;

use super::host::{DepthConvention, HostCamera, Output, OutputEncoding};
use super::plan::{self, BlurPath, CullDepthKey, FramePlan, PlanState};
use super::targets::{make_targets, sizes_of, upload_mesh, Blurred};
use super::uniforms::{cull_reach, FrameUniforms, View};
use super::{FrameOptions, Renderer, Retired, CLEAR_COLOR, GUTTER_RADIUS_TEXELS, TIMESTAMPS};
use crate::error::Result;
use crate::gpu::{Access, Attachment, Cmd};
use crate::kernel::{taps, MAX_TAPS};
use crate::passes::blur::{BlurPush, BlurSettings};
use crate::passes::final_pass::{MaterialImages, SceneConstants};
use crate::passes::screen_space::{FinalDepth, ScreenPush, ScreenTargets};
use crate::passes::shadow::TranslucentCaster;
use crate::passes::sum_of_gaussians::SogTargets;
use crate::passes::texture_lighting::LightMapTargets;
use crate::scene::Scene;

impl Renderer {
    /// Updates sizes and per-slot data, plans the frame and returns the plan.
    pub(super) fn prepare(
        &mut self,
        scene: &Scene,
        slot: usize,
        extent: [u32; 2],
        camera: Option<&HostCamera>,
        opts: &FrameOptions,
    ) -> Result<FramePlan> {
        let view = self.view_of(scene, extent, camera);
        // Free what no frame in flight can still use: anything retired at least one full
        // round of slots ago (the host waited for each slot's fence before reusing it).
        let n = self.slots.len() as u64;
        let now = self.frame_counter;
        self.retired.retain(|(at, _)| now < at + n);
        let q = &scene.quality;
        if self.mesh.reach != cull_reach(scene) {
            // The culling margin changed: the normal cones (vertex data) depend on it.
            let old = std::mem::replace(&mut self.mesh, upload_mesh(&self.ctx, scene)?);
            self.retired.push((now, Retired::Mesh(Box::new(old))));
            self.plan_state = PlanState::default();
        }
        if self.sizes != sizes_of(scene) {
            let old = std::mem::replace(&mut self.targets, make_targets(&self.ctx, scene)?);
            self.retired.push((now, Retired::Targets(Box::new(old))));
            self.sizes = sizes_of(scene);
            self.plan_state = PlanState::default();
        }
        let (uniforms, cull_key, plan) = self.planned(scene, opts, &view);
        self.view = view;
        self.cull_key = plan.cull_depth.then_some(cull_key);
        self.slots[slot].frame.write(0, bytemuck::bytes_of(&uniforms))?;
        // The tap table depends only on (kernel, taps, seed): rebuilt when those change.
        let key = (q.kernel, q.blur_taps, q.seed);
        if self.tap_cache.as_ref().map(|c| c.0) != Some(key) {
            self.tap_cache = Some((key, taps::pack(&taps::table(q.kernel, q.blur_taps, q.seed), MAX_TAPS)));
        }
        let packed = &self.tap_cache.as_ref().expect("filled above").1;
        let s = &mut self.slots[slot];
        s.taps.write(0, bytemuck::cast_slice(packed))?;
        if plan.screen {
            let n = q.screen_taps;
            if self.screen_tap_cache.as_ref().map(|c| c.0) != Some(n) {
                self.screen_tap_cache = Some((n, taps::pack_separable(&taps::separable_kernel(n as usize))));
            }
            let packed = &self.screen_tap_cache.as_ref().expect("filled above").1;
            self.slots[slot].screen_taps.write(0, bytemuck::cast_slice(packed))?;
            let size = [extent[0].max(1), extent[1].max(1)];
            if self.screen_targets.as_ref().map(|t| t.extent()) != Some(size) {
                let new = Box::new(ScreenTargets::new(&self.ctx, size[0], size[1])?);
                if let Some(old) = self.screen_targets.replace(new) {
                    self.retired.push((now, Retired::Screen(old)));
                }
            }
        }
        let s = &mut self.slots[slot];
        // The slot keeps a copy for `timings`, read after the frame's fence.
        s.plan = Some(plan.clone());
        s.names.clear();
        Ok(plan)
    }

    pub(super) fn finish(&mut self, scene: &Scene, plan: &FramePlan, in_b: Blurred) {
        if plan.stretch {
            self.plan_state.stretch = true;
        }
        if let Some(key) = self.cull_key.take() {
            self.plan_state.cull_depth = Some(key);
        }
        if plan.lighting {
            self.result = in_b;
            self.plan_state.last = Some((plan::LightMapKey::new(scene, plan.lighting_variant), self.view));
            self.plan_state.complete = !plan.cull_blur();
            // Only the ping-pong blur writes A again (from its second pass on); the peer
            // reads A once and writes its own images.
            self.light_a_blur = match plan.blur {
                BlurPath::Poisson { passes, .. } => passes,
                BlurPath::SumOfGaussians => 1,
                BlurPath::None => 0,
            };
        }
        self.frame_counter += 1;
    }

    /// The plan the next [`Renderer::render`] of `scene` would follow.
    pub fn plan(&self, scene: &Scene, opts: &FrameOptions) -> FramePlan {
        self.planned(scene, opts, &self.view_of(scene, scene.output, None)).2
    }

    /// The camera of a frame at `extent`: the host's, or the scene's at the target's aspect.
    fn view_of(&self, scene: &Scene, extent: [u32; 2], camera: Option<&HostCamera>) -> View {
        match camera {
            Some(h) => View::of_host(h, self.bound.0),
            None => View::of_camera(&scene.camera, extent[0] as f32 / extent[1].max(1) as f32),
        }
    }

    /// The frame's uniforms, the culling depth's key and the plan, for `scene` from `view`.
    fn planned(&self, scene: &Scene, opts: &FrameOptions, view: &View) -> (FrameUniforms, CullDepthKey, FramePlan) {
        let uniforms = FrameUniforms::new(scene, view, &opts.cull, scene.quality.shadow_map, self.bound);
        let cull_key = CullDepthKey::new(&uniforms, scene.quality.dilate.blurs_gutter(), scene.quality.culling);
        let plan = plan::plan(scene, &self.plan_state, opts, self.bound, self.kernel_nonzero, view, &cull_key);
        (uniforms, cull_key, plan)
    }

    /// Records the passes `plan` asks for; each writes a timestamp after it, so a skipped
    /// pass is absent from the timings. Returns where the blurred map is.
    pub(super) fn record_frame(
        &mut self,
        cmd: &Cmd<'_>,
        scene: &Scene,
        plan: &FramePlan,
        slot: usize,
        output: Output<'_>,
    ) -> Result<Blurred> {
        let mut names = std::mem::take(&mut self.slots[slot].names);
        let r = self.record_passes(cmd, scene, plan, slot, output, &mut names);
        self.slots[slot].names = names;
        r
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_passes(
        &self,
        cmd: &Cmd<'_>,
        scene: &Scene,
        plan: &FramePlan,
        slot: usize,
        output: Output<'_>,
        names: &mut Vec<String>,
    ) -> Result<Blurred> {
        let t = &self.targets;
        let ts = &self.timestamps;
        let frame_ubo = &self.slots[slot].frame;
        let taps_ubo = &self.slots[slot].taps;
        let base = slot as u32 * TIMESTAMPS;
        cmd.reset_queries(ts, base, TIMESTAMPS);
        cmd.timestamp(ts, base, vk::PipelineStageFlags2::TOP_OF_PIPE);
        let mark = |name: &str, names: &mut Vec<String>| {
            names.push(name.to_string());
            cmd.timestamp(ts, base + names.len() as u32, vk::PipelineStageFlags2::ALL_COMMANDS);
        };
        if plan.shadow {
            let casters: &[TranslucentCaster] = if plan.translucent_shadow { &self.casters } else { &[] };
            self.shadow.record(
                cmd,
                &t.shadow,
                &t.translucent_shadow,
                &self.mesh,
                casters,
                frame_ubo,
                scene.quality.pcf_radius,
            );
            mark("shadow", names);
        }
        let mut in_b = self.result;
        if plan.stretch {
            self.lighting.record_stretch(cmd, &self.surface_targets(), &self.mesh, frame_ubo);
            mark("uv_stretch", names);
        }
        if plan.lighting {
            let gutter_runs_blur = scene.quality.dilate.blurs_gutter();
            // What the lighting skips: what a culled blur skips, or else the gutter (unless
            // the dilation blurs it).
            let skip = self.skip_depth(plan.texture_skip, false);
            self.lighting.record(
                cmd,
                &LightMapTargets {
                    light_a: &t.light_a,
                    light_b: &t.light_b,
                    depth: [&t.cull_depth, &t.cull_depth_blur],
                    blur_depth: scene.quality.culling,
                    // A ping-pong blur that shades every texel overwrites all of B; every other
                    // path leaves B as the unblurred map, as A is.
                    copy_to_b: !(matches!(plan.blur, BlurPath::Poisson { culled: false, .. }) && skip.is_none()),
                    skip,
                },
                &t.shadow,
                &t.translucent_shadow,
                &self.material.geometry_map,
                &self.surface_targets(),
                &self.samplers,
                &self.mesh,
                frame_ubo,
                gutter_runs_blur,
                plan.cull_depth,
                plan.lighting_variant,
            )?;
            mark("texture_lighting", names);
            in_b = match plan.blur {
                // The lighting pass left the unblurred light map in A.
                BlurPath::None => Blurred::A,
                BlurPath::Poisson { passes, culled } => {
                    let targets = self.blur_targets(taps_ubo, plan.texture_skip);
                    let settings = BlurSettings { passes, culling: culled, ..blur_settings(scene) };
                    let b = self
                        .blur
                        .record(cmd, &targets, &self.samplers, &settings, |p| mark(&format!("blur.{p}"), names))?;
                    if b {
                        Blurred::B
                    } else {
                        Blurred::A
                    }
                }
                BlurPath::SumOfGaussians => {
                    let sog = t.sog.as_ref().expect("sog targets exist with kernel = sog");
                    self.sog.record(
                        cmd,
                        &SogTargets {
                            light: &t.light_a,
                            num: &sog[0],
                            g: &sog[1],
                            out: &sog[2],
                            den: &sog[3],
                            stretch: &t.stretch,
                            kernel_size_map: &self.material.kernel_size_map,
                        },
                        &self.samplers,
                        scene.quality.blur_taps,
                        scene.mm_per_unit,
                    )?;
                    mark("blur.sog", names);
                    Blurred::Sog
                }
            };
        }
        let light = self.blurred_image(in_b);
        let material = MaterialImages {
            albedo: &self.material.albedo,
            normal: &self.material.normal,
            specular: &self.material.specular,
            exponent: &self.material.exponent,
            geometry: &self.material.geometry_map,
        };
        // The renderer's own target is just another target: its images are dermis's, so the
        // tracker moves them (cleared, then left sampled for readback); a host's get the
        // transitions between the uses the host stated.
        let (color, depth, clear, encoding, convention) = match output {
            Output::Host(h) => {
                cmd.host_image_barrier(h.color(), h.color_states().0, Access::ColorAttachment);
                cmd.host_image_barrier(h.depth(), h.depth_states().0, Access::DepthAttachment);
                (
                    Attachment::Host(h.color()),
                    Attachment::Host(h.depth()),
                    h.clear_color(),
                    h.output_encoding(),
                    h.convention(),
                )
            }
            Output::Own => {
                let o = self.own.as_ref().expect("render() makes the own target first");
                cmd.discard(&[(&o.color, Access::ColorAttachment), (&o.depth, Access::DepthAttachment)]);
                (
                    Attachment::Image(&o.color),
                    Attachment::Image(&o.depth),
                    Some(CLEAR_COLOR),
                    OutputEncoding::Display,
                    DepthConvention::Standard,
                )
            }
        };
        if plan.screen {
            let st = self.screen_targets.as_ref().expect("prepare made the screen targets");
            let final_depth = match output {
                Output::Host(h) => FinalDepth::Host(h.depth()),
                Output::Own => FinalDepth::Own(&self.own.as_ref().expect("made above").depth),
            };
            self.final_pass.record_screen(
                cmd,
                st,
                depth,
                clear.is_some(),
                light,
                &material,
                &self.material.kernel_size_map,
                &self.samplers,
                &self.mesh,
                frame_ubo,
                plan.final_variant,
                SceneConstants::of(scene),
            )?;
            mark("final", names);
            let push = screen_push_from(scene, &self.view, st.extent());
            let screen_taps = &self.slots[slot].screen_taps;
            self.screen.record_blur(
                cmd,
                st,
                &final_depth,
                depth.format(),
                screen_taps,
                &self.samplers,
                &push,
                |p| mark(if p == 0 { "screen.blur.h" } else { "screen.blur.v" }, names),
            )?;
            self.screen.record_composite(
                cmd,
                st,
                color,
                clear,
                &final_depth,
                depth.format(),
                frame_ubo,
                &self.samplers,
            )?;
            mark("screen.composite", names);
        } else {
            self.final_pass.record(
                cmd,
                color,
                depth,
                encoding,
                convention,
                clear,
                light,
                &material,
                &self.samplers,
                &self.mesh,
                frame_ubo,
                plan.final_variant,
                SceneConstants::of(scene),
                plan.draw,
                plan.depth_prepass,
            )?;
        }
        match output {
            Output::Host(h) => {
                cmd.host_image_barrier(h.color(), Access::ColorAttachment, h.color_states().1);
                cmd.host_image_barrier(h.depth(), Access::DepthAttachment, h.depth_states().1);
            }
            Output::Own => {
                let o = self.own.as_ref().expect("made above");
                cmd.transition(&[(&o.color, Access::FragmentSampled), (&o.depth, Access::FragmentSampled)]);
            }
        }
        if !plan.screen {
            mark("final", names);
        }
        Ok(in_b)
    }
}

/// The blur settings a scene asks for.
pub fn blur_settings(scene: &Scene) -> BlurSettings {
    let q = &scene.quality;
    let passes = q.blur_passes;
    // Variances add over passes: each pass uses radius / sqrt(passes) so the total blur
    // radius does not depend on the pass count.
    // The profile-matched kernel's offsets are in mm already (its scale is the kernel size).
    let radius = match q.kernel {
        crate::scene::KernelKind::Uniform => scene.material.max_radius_mm,
        crate::scene::KernelKind::Profile | crate::scene::KernelKind::Sog => 1.0,
    };
    let per_pass = if passes > 0 { radius / (passes as f32).sqrt() } else { 0.0 };
    BlurSettings {
        passes,
        dilate: q.dilate,
        culling: q.culling,
        push: BlurPush {
            inv_size: [1.0 / q.light_map as f32; 2],
            radius_mm: per_pass,
            mm_per_unit: scene.mm_per_unit,
            tap_count: q.blur_taps as i32,
            max_radius_texels: (q.light_map as f32 * 0.125).max(1.0),
            gutter_radius_texels: GUTTER_RADIUS_TEXELS,
        },
    }
}

/// The screen-space diffusion's horizontal pass for `scene` at an output of `extent`, from
/// the scene's camera.
pub fn screen_push(scene: &Scene, extent: [u32; 2]) -> ScreenPush {
    let aspect = extent[0] as f32 / extent[1].max(1) as f32;
    screen_push_from(scene, &View::of_camera(&scene.camera, aspect), extent)
}

/// As [`screen_push`], from `view`.
pub fn screen_push_from(scene: &Scene, view: &View, extent: [u32; 2]) -> ScreenPush {
    ScreenPush {
        dir: [1.0, 0.0],
        inv_size: [1.0 / extent[0].max(1) as f32, 1.0 / extent[1].max(1) as f32],
        proj_scale: extent[1] as f32 * 0.5 / view.tan_half_fov,
        mm_per_unit: scene.mm_per_unit,
        tap_count: scene.quality.screen_taps.min(crate::shader_constants::MAX_SCREEN_TAPS as u32) as i32,
        follow_surface: if scene.quality.screen_follow_surface { 1.0 } else { 0.0 },
    }
}
