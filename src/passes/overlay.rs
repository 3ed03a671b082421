//! A display pass, not a stage of the paper: lines of text over a translucent panel in a
//! corner of the target (the viewer's timings, plan and culled fraction). The font is the
//! public-domain 8×8 bitmap font of the `font8x8` crate, held in a storage buffer; the text
//! is one character code per cell in a per-frame-slot buffer that the host rewrites.

use ash::vk;

use super::FullscreenPipelines;
use crate::error::{Error, Result};
use crate::gpu::{Attachment, Bind, BindingKind, Blend, Buffer, Cmd, Context, Load, MemoryLocation};
use crate::shaders;

use crate::shader_interface::OverlayPush as Push;

/// Font pixels of padding around the text (as in `glsl/overlay.frag`).
const PAD: u32 = 4;

/// The text overlay.
pub struct OverlayPass {
    pipelines: FullscreenPipelines,
    font: Buffer,
    text: Vec<Buffer>,
    cols: usize,
    rows: usize,
}

/// The 128 ASCII glyphs, two u32 per glyph (rows 0–3, rows 4–7; one byte a row, bit 0 the
/// leftmost pixel).
fn font_words() -> Vec<u32> {
    font8x8::legacy::BASIC_LEGACY
        .iter()
        .flat_map(|g| [u32::from_le_bytes([g[0], g[1], g[2], g[3]]), u32::from_le_bytes([g[4], g[5], g[6], g[7]])])
        .collect()
}

impl OverlayPass {
    /// A pass for up to `cols` × `rows` characters, with a text buffer per frame slot.
    pub fn new(ctx: &Context, slots: usize, cols: usize, rows: usize) -> Result<Self> {
        if cols == 0 || rows == 0 {
            return Err(Error::invalid("overlay size", format!("{cols}x{rows}")));
        }
        let font = Buffer::with_data(
            ctx,
            "dermis.overlay.font",
            vk::BufferUsageFlags::STORAGE_BUFFER,
            bytemuck::cast_slice(&font_words()),
        )?;
        let text = (0..slots)
            .map(|i| {
                Buffer::new(
                    ctx,
                    &format!("dermis.overlay.slot{i}.text"),
                    (cols * rows * 4) as u64,
                    vk::BufferUsageFlags::STORAGE_BUFFER,
                    MemoryLocation::CpuToGpu,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let size = std::mem::size_of::<Push>() as u32;
        let bindings = &[BindingKind::Storage, BindingKind::Storage];
        let pipelines =
            FullscreenPipelines::new(ctx, "dermis.overlay", shaders::OVERLAY_FRAG, Blend::Over, bindings, size);
        Ok(OverlayPass { pipelines, font, text, cols, rows })
    }

    /// Writes `lines` into `slot`'s text buffer (the host must have waited for the slot's
    /// previous frame) and draws them at the top-left of `target` (a view in
    /// `COLOR_ATTACHMENT_OPTIMAL`), `scale` screen pixels per font pixel. Lines longer than the
    /// pass's columns, and lines past its rows, are cut; non-ASCII characters show as '?'.
    pub fn record(
        &mut self,
        cmd: &Cmd<'_>,
        slot: usize,
        lines: &[String],
        target: Attachment<'_>,
        scale: u32,
    ) -> Result<()> {
        if lines.is_empty() {
            return Ok(());
        }
        let rows = lines.len().min(self.rows);
        let cols = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0).clamp(1, self.cols);
        let mut cells = vec![b' ' as u32; cols * rows];
        for (r, line) in lines.iter().take(rows).enumerate() {
            for (c, ch) in line.chars().take(cols).enumerate() {
                cells[r * cols + c] = if ch.is_ascii() { ch as u32 } else { b'?' as u32 };
            }
        }
        let buf = self.text.get_mut(slot).ok_or_else(|| Error::invalid("overlay slot", slot.to_string()))?;
        buf.write(0, bytemuck::cast_slice(&cells))?;
        let p = self.pipelines.get(target.format())?;
        let extent = target.extent();
        let scale = scale.max(1);
        let w = ((cols as u32 * 8 + 2 * PAD) * scale).min(extent.width);
        let h = ((rows as u32 * 8 + 2 * PAD) * scale).min(extent.height);
        let push = Push { origin: [0, 0], cols: cols as i32, rows: rows as i32, scale: scale as i32 };
        cmd.begin_label("overlay");
        cmd.begin_rendering_views(extent, &[(target, Load::Load)], None);
        cmd.set_viewport_scissor(vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D { width: w, height: h },
        });
        cmd.bind_pipeline(&p);
        cmd.push_bindings(&p, &[Bind::Storage(&self.font), Bind::Storage(&self.text[slot])]);
        cmd.push_constants(&p, bytemuck::bytes_of(&push));
        cmd.draw(3);
        cmd.end_rendering();
        cmd.end_label();
        Ok(())
    }
}
