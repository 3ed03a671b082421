//! The study's hooks (the `lab` feature): re-running the blur alone for its time, the
//! culling depth's counts, poisoning every target, and reading any target back. The lab,
//! the CLI and the tests turn them on; an engine does not compile them.
use ash::vk;

use super::plan::{PlanState, TextureSkip};
use super::targets::Blurred;
use super::{Renderer, Target};
use crate::error::Result;
use crate::gpu::{self, Access};
use crate::kernel::{taps, MAX_TAPS};
use crate::passes::blur::BlurSettings;

/// Texel counts of a frame's early-Z culling depth ([`Renderer::cull_counts`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CullCounts {
    /// Every texel of the light map (an unculled pass shades the covered ones, and the
    /// gutter too where the dilation blurs it).
    pub texels: usize,
    /// Texels the mesh covers.
    pub covered: usize,
    /// Covered texels the culled lighting skips.
    pub culled: usize,
    /// Covered texels each culled blur pass skips (a narrower margin: at least `culled`);
    /// `None` when the last culling depths were drawn for a scene that does not cull (the
    /// blur's is drawn only for one that does).
    pub culled_blur: Option<usize>,
    /// Every texel the culled blur skips: the culled covered ones and the gutter outside the
    /// mesh (unless the dilation needs the gutter blurred).
    pub skipped: usize,
}

impl CullCounts {
    /// Culled share of the covered texels, by the lighting.
    pub fn culled_fraction(&self) -> f64 {
        self.culled as f64 / self.covered.max(1) as f64
    }

    /// Culled share of the covered texels, by each blur pass (`None`: see `culled_blur`).
    pub fn culled_blur_fraction(&self) -> Option<f64> {
        self.culled_blur.map(|c| c as f64 / self.covered.max(1) as f64)
    }

    /// Skipped share of every texel of the map (culled texels and, unless the dilation
    /// blurs it, the gutter).
    pub fn skipped_fraction(&self) -> f64 {
        self.skipped as f64 / self.texels.max(1) as f64
    }
}

impl Renderer {
    /// Re-runs only the blur of the last frame with `settings` and returns its GPU time in
    /// milliseconds (benchmarks). The culling depth is the last frame's, so the view is the
    /// last frame's too.
    pub fn time_blur(&mut self, settings: &BlurSettings, taps: u32, seed: u64) -> Result<f64> {
        let table = taps::poisson_disc(taps as usize, seed);
        self.time_blur_with(settings, &table)
    }

    /// As [`Renderer::time_blur`], with a given tap table.
    pub fn time_blur_with(&mut self, settings: &BlurSettings, table: &[taps::Tap]) -> Result<f64> {
        self.slots[0].taps.write(0, bytemuck::cast_slice(&taps::pack(table, MAX_TAPS)))?;
        let ts = &self.timestamps;
        let taps_ubo = &self.slots[0].taps;
        let in_b = self.ctx.one_shot(|cmd| {
            cmd.reset_queries(ts, 0, 2);
            cmd.timestamp(ts, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
            let targets = self.blur_targets(taps_ubo, TextureSkip::new(settings.culling, settings.dilate));
            let r = self.blur.record(cmd, &targets, &self.samplers, settings, |_| {})?;
            cmd.timestamp(ts, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
            Ok(r)
        })?;
        self.result = if in_b { Blurred::B } else { Blurred::A };
        self.light_a_blur = settings.passes;
        // The blurred map now is this blur's, not the last frame's.
        self.plan_state = PlanState::default();
        let s = self.timestamps.read(0, 2)?;
        Ok(s[1].saturating_sub(s[0]) as f64 * self.timestamps.period_ns * 1e-6)
    }

    /// Of the texels the mesh covers, the fraction each blur pass culls in the last frame
    /// (the lighting's, where the scene does not cull and no blur depth was drawn).
    pub fn culled_fraction(&self) -> Result<f64> {
        self.cull_counts().map(|c| c.culled_blur_fraction().unwrap_or(c.culled_fraction()))
    }

    /// What the last frame's early-Z culling depth says about every light-map texel.
    pub fn cull_counts(&self) -> Result<CullCounts> {
        let (_, _, _, depth) = self.read(Target::CullDepth)?;
        let blur_drawn = self.plan_state.cull_depth.as_ref().is_some_and(|k| k.culling());
        let blur = if blur_drawn { Some(self.read(Target::CullDepthBlur)?.3) } else { None };
        let test = crate::passes::texture_lighting::CULL_TEST_Z;
        let mut c = CullCounts { texels: depth.len(), ..CullCounts::default() };
        // The culling depths hold z in [0.01, 0.99] on covered texels; the clear is 0 (the
        // gutter runs the blur: slides' dilation) or 1 (it does not).
        for &z in &depth {
            let skipped = z >= test;
            if z > 0.0 && z < 1.0 {
                c.covered += 1;
                c.culled += skipped as usize;
            }
            c.skipped += skipped as usize;
        }
        // Of the same covered texels (the two depths cover the mesh alike).
        c.culled_blur =
            blur.map(|b| depth.iter().zip(&b).filter(|&(&z, &zb)| z > 0.0 && z < 1.0 && zb >= test).count());
        Ok(c)
    }

    /// Fills every colour target with NaN (tests: whatever a pass fails to write shows).
    pub fn poison_targets(&mut self) -> Result<()> {
        // The final image too: made now at the output size the next `render` will use.
        self.own_target(self.own_size)?;
        let t = &self.targets;
        let own = self.own.as_ref().map(|o| &o.color);
        let sog = t.sog.iter().flat_map(|s| s.iter());
        let screen = self.screen_targets.iter().flat_map(|s| s.all());
        for img in [&t.light_a, &t.light_b, &t.stretch, &t.surface_position, &t.surface_normal]
            .into_iter()
            .chain(sog)
            .chain(own)
            .chain(screen)
        {
            gpu::poison(&self.ctx, img, f32::NAN, Access::FragmentSampled)?;
        }
        self.plan_state = PlanState::default();
        Ok(())
    }

    /// Reads a target of the last frame back as f32 channels (top row first).
    pub fn read(&self, target: Target) -> Result<(u32, u32, usize, Vec<f32>)> {
        self.read_target(target)
    }
}
