//! Reading the final image back (and, for the lab, any target: [`Target`]), and PNGs.

use std::path::Path;

use super::Renderer;
use crate::error::{Error, Result};
use crate::gpu;
use crate::image_io::save_png_atomic;

/// An intermediate or final image of a frame, for readback and `--dump`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(not(feature = "lab"), allow(dead_code))]
pub enum Target {
    /// The key light's shadow map (depth).
    ShadowMap,
    /// The translucent shadow buffer (RGB absorbance, A opaque depth).
    TranslucentShadow,
    /// Ping-pong light map A (the unblurred light map until a second blur pass).
    LightMapA,
    /// Ping-pong light map B.
    LightMapB,
    /// The light map the final pass reads (after the blur).
    Blurred,
    /// UV stretch (world units per texel).
    Stretch,
    /// Texture-space culling depth: the lighting's (the wider margin).
    CullDepth,
    /// The blur's culling depth (the narrower margin).
    CullDepthBlur,
    /// The final image (RGBA8, sRGB-encoded).
    Final,
    /// The final image's depth (1 where the head is not: its coverage, for comparing a
    /// host's frame with [`Renderer::render`]'s on the head's pixels only).
    FinalDepth,
    /// Screen-space diffusion: the final pass's unblurred irradiance (rgb) and kernel size (a).
    ScreenDiffuse,
    /// Screen-space diffusion: the irradiance after both 1-D passes (rgb), kernel size (a);
    /// alpha −1 where the passes were culled.
    ScreenBlurred,
    /// Screen-space diffusion: the first (horizontal) pass's output; alpha −1 where the
    /// pass was culled ([`crate::passes::screen_space::PING_CLEAR`]).
    ScreenPing,
    /// Screen-space diffusion: specular and rim.
    ScreenSpecular,
    /// Screen-space diffusion: linear albedo.
    ScreenAlbedo,
    /// Screen-space diffusion: view depth (mesh units), 0 off the skin.
    ScreenDepth,
}

impl Renderer {
    /// Reads a target of the last frame back as f32 channels (top row first).
    pub(crate) fn read_target(&self, target: Target) -> Result<(u32, u32, usize, Vec<f32>)> {
        let t = &self.targets;
        let img = match target {
            Target::ShadowMap => &t.shadow,
            Target::TranslucentShadow => &t.translucent_shadow,
            Target::LightMapA => &t.light_a,
            Target::LightMapB => &t.light_b,
            Target::Blurred => self.blurred_image(self.result),
            Target::Stretch => &t.stretch,
            Target::CullDepth => &t.cull_depth,
            Target::CullDepthBlur => &t.cull_depth_blur,
            Target::ScreenDiffuse
            | Target::ScreenBlurred
            | Target::ScreenPing
            | Target::ScreenSpecular
            | Target::ScreenAlbedo
            | Target::ScreenDepth => {
                let st = self.screen_targets.as_ref().ok_or_else(|| {
                    Error::invalid("read", "the screen-space targets exist after a frame with diffusion = \"screen\"")
                })?;
                match target {
                    Target::ScreenDiffuse => &st.diffuse,
                    Target::ScreenBlurred => &st.out,
                    Target::ScreenPing => &st.ping,
                    Target::ScreenSpecular => &st.specular,
                    Target::ScreenAlbedo => &st.albedo,
                    _ => &st.depth,
                }
            }
            Target::Final | Target::FinalDepth => match &self.own {
                Some(o) if target == Target::Final => &o.color,
                Some(o) => &o.depth,
                None => {
                    return Err(Error::invalid(
                        "read",
                        "the final image exists after Renderer::render (record draws into the host's)",
                    ))
                }
            },
        };
        let (_, ch) = gpu::format_info(img.format).expect("dermis formats are known");
        let data = gpu::read_image(&self.ctx, img)?;
        Ok((img.extent.width, img.extent.height, ch, data))
    }

    /// Reads the final image as RGBA8.
    pub fn read_final_rgba8(&self) -> Result<(u32, u32, Vec<u8>)> {
        let (w, h, _, d) = self.read_target(Target::Final)?;
        Ok((w, h, d.iter().map(|v| crate::color::unorm8(*v)).collect()))
    }

    /// Writes the final image to `path` as a PNG, atomically (temporary file, then rename).
    pub fn save_final_png(&self, path: &Path) -> Result<()> {
        let (w, h, px) = self.read_final_rgba8()?;
        save_png_atomic(path, w, h, image::ColorType::Rgba8, &px)
    }
}
