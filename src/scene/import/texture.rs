//! Material textures: loaded from files or baked by dermis, kept on the CPU until upload.

use std::path::Path;

use crate::error::{Error, Result};

/// Texel layout of a [`TextureData`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelFormat {
    /// 8-bit RGBA, sRGB-encoded colour.
    Srgba8,
    /// 8-bit RGBA, linear data (normal maps).
    Rgba8,
    /// 8-bit single channel, linear data.
    R8,
}

/// CPU-side texture, tightly packed, top row first.
#[derive(Clone, Debug)]
pub struct TextureData {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Layout.
    pub format: TexelFormat,
    /// Texels.
    pub bytes: Vec<u8>,
}

/// Largest texture side dermis loads.
pub const MAX_TEXTURE_SIDE: u32 = 8192;

impl TextureData {
    /// A 1×1 texture of one value.
    pub fn constant(format: TexelFormat, value: [f32; 4]) -> Self {
        let q = crate::color::unorm8;
        let bytes = match format {
            TexelFormat::R8 => vec![q(value[0])],
            TexelFormat::Srgba8 => {
                let e = |v: f32| q(crate::color::srgb_encode_f32(v));
                vec![e(value[0]), e(value[1]), e(value[2]), 255]
            }
            TexelFormat::Rgba8 => vec![q(value[0]), q(value[1]), q(value[2]), q(value[3])],
        };
        TextureData { width: 1, height: 1, format, bytes }
    }

    /// Loads an image file. Grey images are expanded for RGBA formats, colour images are
    /// reduced to luma for single-channel formats, and 16-bit images to 8 bits.
    pub fn load(path: &Path, format: TexelFormat) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::asset(path, e))?;
        Self::decode(&bytes, path, format)
    }

    /// Decodes an image file's bytes; `path` names it in errors. Images whose header
    /// claims more than [`MAX_TEXTURE_SIDE`] texels a side are refused before decoding.
    pub fn decode(bytes: &[u8], path: &Path, format: TexelFormat) -> Result<Self> {
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| Error::asset(path, format!("cannot read image: {e}")))?;
        let (w, h) = reader.into_dimensions().map_err(|e| Error::asset(path, format!("cannot decode image: {e}")))?;
        if w == 0 || h == 0 || w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
            return Err(Error::asset(path, format!("{w}x{h} is outside 1..={MAX_TEXTURE_SIDE} texels")));
        }
        let img =
            image::load_from_memory(bytes).map_err(|e| Error::asset(path, format!("cannot decode image: {e}")))?;
        let bytes = match format {
            TexelFormat::R8 => img.to_luma8().into_raw(),
            _ => img.to_rgba8().into_raw(),
        };
        Ok(TextureData { width: img.width(), height: img.height(), format, bytes })
    }

    /// From a baked float map (1 or 3 channels).
    pub fn from_map(map: &crate::scene::bake::FloatMap, format: TexelFormat) -> Self {
        let srgb = format == TexelFormat::Srgba8;
        let q = map.to_u8(srgb);
        let bytes = match (format, map.channels) {
            (TexelFormat::R8, 1) => q,
            (TexelFormat::R8, c) => q.chunks_exact(c).map(|t| t[0]).collect(),
            (_, 1) => q.iter().flat_map(|&v| [v, v, v, 255]).collect(),
            (_, 3) => q.chunks_exact(3).flat_map(|t| [t[0], t[1], t[2], 255]).collect(),
            (_, _) => q,
        };
        TextureData { width: map.width, height: map.height, format, bytes }
    }

    /// The texture encoded as PNG bytes (grey for single-channel textures).
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        let color = match self.format {
            TexelFormat::R8 => image::ExtendedColorType::L8,
            _ => image::ExtendedColorType::Rgba8,
        };
        let mut out = std::io::Cursor::new(vec![]);
        image::write_buffer_with_format(&mut out, &self.bytes, self.width, self.height, color, image::ImageFormat::Png)
            .map_err(|e| Error::asset("png", e))?;
        Ok(out.into_inner())
    }

    /// Writes the texture as a PNG (for `--dump`).
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let r = match self.format {
            TexelFormat::R8 => image::save_buffer(path, &self.bytes, self.width, self.height, image::ColorType::L8),
            _ => image::save_buffer(path, &self.bytes, self.width, self.height, image::ColorType::Rgba8),
        };
        r.map_err(|e| Error::asset(path, e))
    }
}
