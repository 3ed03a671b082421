//! The modern engines' peer, in the same harness: screen-space subsurface scattering
//! (Jimenez, Zsolnai, Jarabo, Freude, Auzinger, Wu, von der Pahlen, Wimmer, Gutierrez:
//! "Separable Subsurface Scattering", CGF 2015; written here from d'Eon's profile, not from
//! their code). The final pass, in its screen variant (`final_screen.frag`), writes the
//! G-buffer: the unblurred irradiance and the kernel size, the specular (and rim) apart, the
//! albedo, the view depth. Two separable 1-D passes (`ssss.frag`, horizontal then vertical)
//! blur the irradiance with the profile's marginal, its millimetres projected through each
//! pixel's depth, weighted by the 3-D distance to follow the surface at silhouettes; the
//! composite (`ssss_composite.frag`) applies the albedo, adds the specular, tone-maps.
//!
//! Every pass draws a full-screen triangle at z = 1 against the final pass's depth with
//! compare GREATER and writes off (`fullscreen_far.vert`): the background's cleared depth
//! fails, so only the pixels the mesh covers run the shaders (early-Z, the counterpart of the
//! texture-space culling).

use ash::vk;

use super::Samplers;
use crate::error::Result;
use crate::gpu::{
    Access, Attachment, Bind, BindingKind, Blend, Buffer, Cmd, Context, Image, ImageKind, Load, Pipeline,
    PipelineCache, PipelineDesc, VertexInput,
};
use crate::shaders;

/// Format of the irradiance, specular and albedo targets.
pub const SCREEN_COLOR_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Format of the view-depth target.
pub const SCREEN_DEPTH_FORMAT: vk::Format = vk::Format::R32_SFLOAT;
/// The formats of the final pass's screen outputs, in attachment order.
pub const GBUFFER_FORMATS: [vk::Format; 4] =
    [SCREEN_COLOR_FORMAT, SCREEN_COLOR_FORMAT, SCREEN_COLOR_FORMAT, SCREEN_DEPTH_FORMAT];
/// What each 1-D pass's target holds where it did not run (the culled background): alpha
/// −1 (a pixel the pass ran on holds k ≥ 0 there, or −2 off the skin).
pub const PING_CLEAR: [f32; 4] = [0.0, 0.0, 0.0, -1.0];

pub use crate::shader_interface::ScreenPush;

/// The screen-space targets, at the output's size.
pub struct ScreenTargets {
    /// rgb: the final pass's unblurred irradiance E, a: kernel size.
    pub diffuse: Image,
    /// The first (horizontal) pass's output.
    pub ping: Image,
    /// The second (vertical) pass's output: the blurred irradiance, a: kernel size.
    pub out: Image,
    /// rgb: specular and rim.
    pub specular: Image,
    /// rgb: linear albedo.
    pub albedo: Image,
    /// View depth, mesh units; 0 off the skin.
    pub depth: Image,
}

impl ScreenTargets {
    /// Makes them at `w` × `h`.
    pub fn new(ctx: &Context, w: u32, h: u32) -> Result<Self> {
        let img = |n: &str, f| Image::new(ctx, n, ImageKind::ColorTarget, f, w, h);
        Ok(ScreenTargets {
            diffuse: img("dermis.screen.diffuse", SCREEN_COLOR_FORMAT)?,
            ping: img("dermis.screen.ping", SCREEN_COLOR_FORMAT)?,
            out: img("dermis.screen.out", SCREEN_COLOR_FORMAT)?,
            specular: img("dermis.screen.specular", SCREEN_COLOR_FORMAT)?,
            albedo: img("dermis.screen.albedo", SCREEN_COLOR_FORMAT)?,
            depth: img("dermis.screen.depth", SCREEN_DEPTH_FORMAT)?,
        })
    }

    /// Their size.
    pub fn extent(&self) -> [u32; 2] {
        [self.diffuse.extent.width, self.diffuse.extent.height]
    }

    /// The G-buffer in the final pass's attachment order.
    pub fn gbuffer(&self) -> [&Image; 4] {
        [&self.diffuse, &self.specular, &self.albedo, &self.depth]
    }

    /// Every image (for poisoning).
    pub fn all(&self) -> [&Image; 6] {
        [&self.diffuse, &self.ping, &self.out, &self.specular, &self.albedo, &self.depth]
    }
}

/// The final depth the passes test against: the renderer's own image (tracked) or a host's
/// (its use stated: it is a depth attachment before and after).
pub enum FinalDepth<'a> {
    /// dermis's own.
    Own(&'a Image),
    /// The host's.
    Host(&'a crate::gpu::HostImage),
}

impl FinalDepth<'_> {
    fn attachment(&self) -> Attachment<'_> {
        match self {
            FinalDepth::Own(i) => Attachment::Image(i),
            FinalDepth::Host(h) => Attachment::Host(h),
        }
    }

    fn to_test(&self, cmd: &Cmd<'_>) {
        match self {
            FinalDepth::Own(i) => cmd.transition(&[(i, Access::DepthTestReadOnly)]),
            FinalDepth::Host(h) => cmd.host_image_barrier(h, Access::DepthAttachment, Access::DepthTestReadOnly),
        }
    }

    /// Back to the depth attachment the final pass left (the caller's next use expects it).
    fn restore(&self, cmd: &Cmd<'_>) {
        match self {
            FinalDepth::Own(i) => cmd.transition(&[(i, Access::DepthAttachment)]),
            FinalDepth::Host(h) => cmd.host_image_barrier(h, Access::DepthTestReadOnly, Access::DepthAttachment),
        }
    }
}

/// The blur and composite pipelines.
pub struct ScreenSpacePass {
    ctx: Context,
    blur: PipelineCache<(vk::Format, bool)>,
    composite: PipelineCache<(vk::Format, vk::Format)>,
}

impl ScreenSpacePass {
    /// Creates the pass; pipelines are built on first use for the depth (and colour) formats
    /// they meet.
    pub fn new(ctx: &Context) -> Self {
        ScreenSpacePass { ctx: ctx.clone(), blur: PipelineCache::default(), composite: PipelineCache::default() }
    }

    fn blur_pipeline(&self, depth: vk::Format, follow: bool) -> Result<std::sync::Arc<Pipeline>> {
        self.blur.get((depth, follow), || {
            Ok(std::sync::Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: "dermis.screen.blur",
                    vertex: shaders::FULLSCREEN_FAR_VERT,
                    fragment: Some(shaders::SSSS_FRAG),
                    vertex_input: VertexInput::None,
                    color_formats: &[SCREEN_COLOR_FORMAT],
                    color_write_masks: &[],
                    blend: Blend::None,
                    depth: Some(super::early_z_skip(depth)),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[BindingKind::SampledImage, BindingKind::SampledImage, BindingKind::Uniform],
                    push_constant_size: std::mem::size_of::<ScreenPush>() as u32,
                    specialization: &[(0, follow as u32)],
                },
            )?))
        })
    }

    fn composite_pipeline(&self, color: vk::Format, depth: vk::Format) -> Result<std::sync::Arc<Pipeline>> {
        self.composite.get((color, depth), || {
            Ok(std::sync::Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: "dermis.screen.composite",
                    vertex: shaders::FULLSCREEN_FAR_VERT,
                    fragment: Some(shaders::SSSS_COMPOSITE_FRAG),
                    vertex_input: VertexInput::None,
                    color_formats: &[color],
                    color_write_masks: &[],
                    blend: Blend::None,
                    depth: Some(super::early_z_skip(depth)),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[
                        BindingKind::Uniform,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                    ],
                    push_constant_size: 0,
                    specialization: &[],
                },
            )?))
        })
    }

    /// Records the two 1-D passes over `t` (the final pass has written its G-buffer and
    /// `depth`, which is left a depth attachment as it was found). `push` is the
    /// horizontal pass's; the vertical one swaps `dir`. `on_pass(i)` after each (timestamps).
    #[allow(clippy::too_many_arguments)]
    pub fn record_blur(
        &self,
        cmd: &Cmd<'_>,
        t: &ScreenTargets,
        depth: &FinalDepth<'_>,
        depth_format: vk::Format,
        taps: &Buffer,
        samplers: &Samplers,
        push: &ScreenPush,
        mut on_pass: impl FnMut(u32),
    ) -> Result<()> {
        let pipeline = self.blur_pipeline(depth_format, push.follow_surface > 0.5)?;
        depth.to_test(cmd);
        let ext = t.diffuse.extent;
        // Horizontal: diffuse → ping (cleared, so the culled background holds PING_CLEAR).
        // Vertical: ping → out.
        for (i, (src, dst, dir)) in
            [(&t.diffuse, &t.ping, [1.0, 0.0]), (&t.ping, &t.out, [0.0, 1.0])].into_iter().enumerate()
        {
            cmd.begin_label(if i == 0 { "screen blur h" } else { "screen blur v" });
            cmd.transition(&[(src, Access::FragmentSampled), (&t.depth, Access::FragmentSampled)]);
            cmd.discard(&[(dst, Access::ColorAttachment)]);
            let load = Load::Clear(PING_CLEAR);
            cmd.begin_rendering_views(
                ext,
                &[(Attachment::Image(dst), load)],
                Some((depth.attachment(), Load::Load, false)),
            );
            cmd.bind_pipeline(&pipeline);
            cmd.push_bindings(
                &pipeline,
                &[
                    Bind::Sampled(src, &samplers.nearest),
                    Bind::Sampled(&t.depth, &samplers.nearest),
                    Bind::Uniform(taps),
                ],
            );
            let p = ScreenPush { dir, ..*push };
            cmd.push_constants(&pipeline, bytemuck::bytes_of(&p));
            cmd.draw(3);
            cmd.end_rendering();
            cmd.end_label();
            on_pass(i as u32);
        }
        depth.restore(cmd);
        Ok(())
    }

    /// Records the composite into `color` (a colour attachment already in
    /// `COLOR_ATTACHMENT_OPTIMAL`, cleared first when `clear` is given), testing `depth`.
    #[allow(clippy::too_many_arguments)]
    pub fn record_composite(
        &self,
        cmd: &Cmd<'_>,
        t: &ScreenTargets,
        color: Attachment<'_>,
        clear: Option<[f32; 4]>,
        depth: &FinalDepth<'_>,
        depth_format: vk::Format,
        frame: &Buffer,
        samplers: &Samplers,
    ) -> Result<()> {
        let pipeline = self.composite_pipeline(color.format(), depth_format)?;
        cmd.transition(&[
            (&t.out, Access::FragmentSampled),
            (&t.specular, Access::FragmentSampled),
            (&t.albedo, Access::FragmentSampled),
            (&t.depth, Access::FragmentSampled),
        ]);
        depth.to_test(cmd);
        cmd.begin_label("screen composite");
        let load = clear.map_or(Load::Load, Load::Clear);
        cmd.begin_rendering_views(color.extent(), &[(color, load)], Some((depth.attachment(), Load::Load, false)));
        cmd.bind_pipeline(&pipeline);
        cmd.push_bindings(
            &pipeline,
            &[
                Bind::Uniform(frame),
                Bind::Sampled(&t.out, &samplers.nearest),
                Bind::Sampled(&t.specular, &samplers.nearest),
                Bind::Sampled(&t.albedo, &samplers.nearest),
                Bind::Sampled(&t.depth, &samplers.nearest),
            ],
        );
        cmd.draw(3);
        cmd.end_rendering();
        cmd.end_label();
        depth.restore(cmd);
        Ok(())
    }
}
