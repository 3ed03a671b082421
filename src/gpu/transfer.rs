//! Uploads, readbacks and poisoning, through one-shot submits.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::barrier::Access;
use super::resources::{Buffer, Image, ImageKind};
use super::Context;
use crate::error::{Error, Result};

/// Bytes per texel and channel count of the formats dermis reads and writes.
pub fn format_info(format: vk::Format) -> Option<(usize, usize)> {
    Some(match format {
        vk::Format::R8_UNORM => (1, 1),
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => (4, 4),
        vk::Format::R16_SFLOAT => (2, 1),
        vk::Format::R16G16_SFLOAT => (4, 2),
        vk::Format::R16G16B16A16_SFLOAT => (8, 4),
        vk::Format::R32_SFLOAT | vk::Format::D32_SFLOAT => (4, 1),
        vk::Format::R32G32_SFLOAT => (8, 2),
        vk::Format::R32G32B32A32_SFLOAT => (16, 4),
        _ => return None,
    })
}

/// IEEE half to f32.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) as u32) << 31;
    let exp = ((h >> 10) & 0x1f) as u32;
    let mant = (h & 0x3ff) as u32;
    let bits = match (exp, mant) {
        (0, 0) => sign,
        (0, m) => {
            // Subnormal: normalise.
            let mut e = 127 - 15 + 1;
            let mut m = m;
            while m & 0x400 == 0 {
                m <<= 1;
                e -= 1;
            }
            sign | ((e as u32) << 23) | ((m & 0x3ff) << 13)
        }
        (31, 0) => sign | 0x7f80_0000,
        (31, m) => sign | 0x7f80_0000 | (m << 13),
        (e, m) => sign | ((e + 127 - 15) << 23) | (m << 13),
    };
    f32::from_bits(bits)
}

/// f32 to IEEE half (round to nearest even, overflow to infinity).
pub fn f32_to_f16(f: f32) -> u16 {
    let b = f.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let mant = b & 0x7f_ffff;
    if exp == 255 {
        return sign | 0x7c00 | if mant != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 31 {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = (mant | 0x80_0000) >> (1 - e);
        let round = (m >> 12) & 1;
        return sign | ((m >> 13) + round) as u16;
    }
    let m = mant >> 13;
    let rest = mant & 0x1fff;
    let mut h = sign as u32 | ((e as u32) << 10) | m;
    if rest > 0x1000 || (rest == 0x1000 && (m & 1) == 1) {
        h += 1;
    }
    h as u16
}

fn decode(format: vk::Format, bytes: &[u8]) -> Vec<f32> {
    match format {
        vk::Format::R8_UNORM | vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => {
            bytes.iter().map(|b| *b as f32 / 255.0).collect()
        }
        vk::Format::R16_SFLOAT | vk::Format::R16G16_SFLOAT | vk::Format::R16G16B16A16_SFLOAT => {
            bytes.chunks_exact(2).map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]]))).collect()
        }
        _ => bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect(),
    }
}

/// Reads an image back as f32 channels (row-major, top row first). The image is left in
/// the use it was in ([`Image::state`]). sRGB formats come back encoded (raw bytes / 255).
pub fn read_image(ctx: &Context, img: &Image) -> Result<Vec<f32>> {
    let current = img.state();
    let (bpp, _) = format_info(img.format)
        .ok_or_else(|| Error::invalid("readback format", format!("{:?} of {}", img.format, img.name())))?;
    if current == Access::Undefined {
        return Err(Error::invalid("readback", format!("{} has undefined contents", img.name())));
    }
    let size = (img.extent.width as u64) * (img.extent.height as u64) * bpp as u64;
    let buf = Buffer::new(
        ctx,
        &format!("{}.readback", img.name()),
        size,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    ctx.one_shot(|cmd| {
        cmd.transition(&[(img, Access::TransferSrc)]);
        cmd.copy_image_to_buffer(img, &buf);
        cmd.transition(&[(img, current)]);
        cmd.memory_barrier(
            (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE),
            (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
        );
        Ok(())
    })?;
    Ok(decode(img.format, buf.read()?))
}

/// Creates a sampled texture from tightly packed texel bytes. It is left in
/// [`Access::FragmentSampled`].
pub fn upload_texture(
    ctx: &Context,
    name: &str,
    format: vk::Format,
    width: u32,
    height: u32,
    bytes: &[u8],
) -> Result<Image> {
    let (bpp, _) = format_info(format).ok_or_else(|| Error::invalid("texture format", format!("{format:?}")))?;
    let expect = width as usize * height as usize * bpp;
    if bytes.len() != expect {
        return Err(Error::invalid(
            "texture data",
            format!("{name}: {} bytes, {width}x{height} {format:?} needs {expect}", bytes.len()),
        ));
    }
    let img = Image::new(ctx, name, ImageKind::Texture, format, width, height)?;
    let mut staging = Buffer::new(
        ctx,
        &format!("{name}.staging"),
        bytes.len() as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    staging.write(0, bytes)?;
    ctx.one_shot(|cmd| {
        cmd.discard(&[(&img, Access::TransferDst)]);
        cmd.copy_buffer_to_image(&staging, &img);
        cmd.transition(&[(&img, Access::FragmentSampled)]);
        Ok(())
    })?;
    Ok(img)
}

/// Fills a colour image with `value` (NaN to poison outputs in tests) and leaves it in `then`.
pub fn poison(ctx: &Context, img: &Image, value: f32, then: Access) -> Result<()> {
    fill(ctx, img, [value; 4], then)
}

/// Fills a depth image with `depth` and leaves it in `then`.
pub fn fill_depth(ctx: &Context, img: &Image, depth: f32, then: Access) -> Result<()> {
    ctx.one_shot(|cmd| {
        cmd.discard(&[(img, Access::TransferDst)]);
        cmd.clear_depth(img, depth);
        cmd.transition(&[(img, then)]);
        Ok(())
    })
}

/// Fills a colour image with one colour and leaves it in `then`.
pub fn fill(ctx: &Context, img: &Image, value: [f32; 4], then: Access) -> Result<()> {
    ctx.one_shot(|cmd| {
        cmd.discard(&[(img, Access::TransferDst)]);
        cmd.clear_color(img, value);
        cmd.transition(&[(img, then)]);
        Ok(())
    })
}
