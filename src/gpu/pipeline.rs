//! Graphics pipelines for dynamic rendering, with push descriptors and specialization
//! constants. One [`Pipeline`] owns its set layout, pipeline layout and pipeline.

use ash::vk;

use super::Context;
use crate::error::{Error, Result, VkResultExt};

/// What a descriptor binding holds. The binding number is its index in
/// [`PipelineDesc::bindings`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// `sampler2D` / `sampler2DShadow`.
    SampledImage,
    /// A uniform buffer.
    Uniform,
    /// A storage buffer.
    Storage,
}

/// One attribute of an interleaved vertex buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexAttribute {
    /// Shader input location.
    pub location: u32,
    /// Its format.
    pub format: vk::Format,
    /// Byte offset in the vertex.
    pub offset: u32,
}

/// Vertex input layout. The layer above says what a vertex is (`passes::MESH_VERTEX`, from
/// the mesh's `Vertex` with `offset_of!`); this one only maps it to Vulkan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexInput<'a> {
    /// No vertex buffers (full-screen triangle from `gl_VertexIndex`).
    None,
    /// One interleaved buffer at binding 0: `stride` bytes a vertex, of whose `attributes`
    /// the pipeline takes those at `locations`, exactly those the vertex shader consumes.
    Buffer {
        /// Bytes per vertex.
        stride: u32,
        /// Every attribute of the vertex.
        attributes: &'a [VertexAttribute],
        /// The locations the vertex shader reads.
        locations: &'a [u32],
    },
}

/// Blending of colour attachment 0 (all attachments get the same state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    /// Overwrite.
    None,
    /// dst += src for RGB, alpha kept by the write mask.
    AdditiveRgb,
    /// dst += src for RGB, alpha replaced by src.
    AccumulateRgb,
    /// Premultiplied "over": dst = src + (1 − src.a)·dst for RGB; dst alpha kept.
    Over,
}

/// Depth state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DepthState {
    /// Format of the depth attachment.
    pub format: vk::Format,
    /// Test on.
    pub test: bool,
    /// Write on.
    pub write: bool,
    /// Compare op when testing.
    pub compare: vk::CompareOp,
    /// Depth bias set dynamically (`vkCmdSetDepthBias`).
    pub dynamic_bias: bool,
}

/// Everything needed to build a pipeline.
pub struct PipelineDesc<'a> {
    /// Debug name.
    pub name: &'a str,
    /// Vertex shader SPIR-V bytes.
    pub vertex: &'a [u8],
    /// Fragment shader SPIR-V bytes; `None` for depth-only passes.
    pub fragment: Option<&'a [u8]>,
    /// Vertex layout.
    pub vertex_input: VertexInput<'a>,
    /// Formats of the colour attachments.
    pub color_formats: &'a [vk::Format],
    /// Colour write masks per attachment; empty means RGBA for all.
    pub color_write_masks: &'a [vk::ColorComponentFlags],
    /// Blending.
    pub blend: Blend,
    /// Depth attachment and state.
    pub depth: Option<DepthState>,
    /// Face culling.
    pub cull: vk::CullModeFlags,
    /// Descriptor bindings (push descriptors), visible to both stages.
    pub bindings: &'a [BindingKind],
    /// Push-constant bytes, visible to both stages.
    pub push_constant_size: u32,
    /// Specialization constants (id, value), given to both stages.
    pub specialization: &'a [(u32, u32)],
}

/// A graphics pipeline and its layouts.
pub struct Pipeline {
    ctx: Context,
    pub(crate) raw: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    pub(crate) push_constant_size: u32,
    pub(crate) bindings: Vec<BindingKind>,
}

fn module(ctx: &Context, name: &str, bytes: &[u8]) -> Result<vk::ShaderModule> {
    let words = ash::util::read_spv(&mut std::io::Cursor::new(bytes))
        .map_err(|e| Error::invalid("SPIR-V", format!("{name}: {e}")))?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: words is valid SPIR-V produced by build.rs and checked by the spirv test.
    let m = unsafe { ctx.device().create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
    ctx.name(m, name);
    Ok(m)
}

impl Pipeline {
    /// Builds the pipeline.
    pub fn new(ctx: &Context, desc: &PipelineDesc<'_>) -> Result<Self> {
        let d = ctx.device();
        let stages_all = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let bindings: Vec<_> = desc
            .bindings
            .iter()
            .enumerate()
            .map(|(i, k)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(match k {
                        BindingKind::SampledImage => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                        BindingKind::Uniform => vk::DescriptorType::UNIFORM_BUFFER,
                        BindingKind::Storage => vk::DescriptorType::STORAGE_BUFFER,
                    })
                    .descriptor_count(1)
                    .stage_flags(stages_all)
            })
            .collect();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&bindings);
        // SAFETY: valid device and create infos throughout; partial objects are destroyed
        // by `Drop` of the half-built `Pipeline` on error.
        let set_layout =
            unsafe { d.create_descriptor_set_layout(&set_info, None) }.vk("vkCreateDescriptorSetLayout")?;
        let mut p = Pipeline {
            ctx: ctx.clone(),
            raw: vk::Pipeline::null(),
            layout: vk::PipelineLayout::null(),
            set_layout,
            push_constant_size: desc.push_constant_size,
            bindings: desc.bindings.to_vec(),
        };
        let ranges = [vk::PushConstantRange::default().stage_flags(stages_all).offset(0).size(desc.push_constant_size)];
        let set_layouts = [set_layout];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if desc.push_constant_size > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        // SAFETY: the device is valid; the set layout was created above and the ranges live for the
        // call.
        p.layout = unsafe { d.create_pipeline_layout(&layout_info, None) }.vk("vkCreatePipelineLayout")?;
        ctx.name(p.layout, &format!("{}.layout", desc.name));
        ctx.name(set_layout, &format!("{}.set_layout", desc.name));

        let vs = module(ctx, &format!("{}.vert", desc.name), desc.vertex)?;
        let fs = match desc.fragment {
            Some(f) => match module(ctx, &format!("{}.frag", desc.name), f) {
                Ok(m) => Some(m),
                Err(e) => {
                    // SAFETY: `vs` was created above and is used by nothing yet.
                    unsafe { d.destroy_shader_module(vs, None) };
                    return Err(e);
                }
            },
            None => None,
        };
        let spec_entries: Vec<_> = desc
            .specialization
            .iter()
            .enumerate()
            .map(|(i, (id, _))| vk::SpecializationMapEntry { constant_id: *id, offset: (i * 4) as u32, size: 4 })
            .collect();
        let spec_data: Vec<u8> = desc.specialization.iter().flat_map(|(_, v)| v.to_le_bytes()).collect();
        let spec = vk::SpecializationInfo::default().map_entries(&spec_entries).data(&spec_data);
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs)
            .name(c"main")
            .specialization_info(&spec)];
        if let Some(fs) = fs {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs)
                    .name(c"main")
                    .specialization_info(&spec),
            );
        }
        let used: Vec<vk::VertexInputAttributeDescription>;
        let vb: [vk::VertexInputBindingDescription; 1];
        let vertex_input = match desc.vertex_input {
            VertexInput::None => vk::PipelineVertexInputStateCreateInfo::default(),
            VertexInput::Buffer { stride, attributes, locations } => {
                vb =
                    [vk::VertexInputBindingDescription { binding: 0, stride, input_rate: vk::VertexInputRate::VERTEX }];
                used = attributes
                    .iter()
                    .filter(|a| locations.contains(&a.location))
                    .map(|a| vk::VertexInputAttributeDescription {
                        location: a.location,
                        binding: 0,
                        format: a.format,
                        offset: a.offset,
                    })
                    .collect();
                vk::PipelineVertexInputStateCreateInfo::default()
                    .vertex_binding_descriptions(&vb)
                    .vertex_attribute_descriptions(&used)
            }
        };
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let depth_bias = desc.depth.map(|d| d.dynamic_bias).unwrap_or(false);
        let rs = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .depth_bias_enable(depth_bias)
            .line_width(1.0);
        let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let ds = match desc.depth {
            Some(dep) => vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(dep.test)
                .depth_write_enable(dep.write)
                .depth_compare_op(dep.compare),
            None => vk::PipelineDepthStencilStateCreateInfo::default(),
        };
        let attachments: Vec<_> = (0..desc.color_formats.len())
            .map(|i| {
                let mask = desc.color_write_masks.get(i).copied().unwrap_or(vk::ColorComponentFlags::RGBA);
                let a = vk::PipelineColorBlendAttachmentState::default().color_write_mask(mask);
                match desc.blend {
                    Blend::None => a,
                    Blend::AdditiveRgb => a
                        .blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::ONE)
                        .dst_color_blend_factor(vk::BlendFactor::ONE)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ZERO)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                        .alpha_blend_op(vk::BlendOp::ADD),
                    Blend::AccumulateRgb => a
                        .blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::ONE)
                        .dst_color_blend_factor(vk::BlendFactor::ONE)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ONE)
                        .dst_alpha_blend_factor(vk::BlendFactor::ZERO)
                        .alpha_blend_op(vk::BlendOp::ADD),
                    Blend::Over => a
                        .blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::ONE)
                        .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ZERO)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                        .alpha_blend_op(vk::BlendOp::ADD),
                }
            })
            .collect();
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let mut dyn_states = vec![vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        if depth_bias {
            dyn_states.push(vk::DynamicState::DEPTH_BIAS);
        }
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dyn_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth.map(|d| d.format).unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dynamic)
            .layout(p.layout)
            .push_next(&mut rendering);
        // SAFETY: every handle in `info` was created above and is alive; the pointed-to structs
        // live for the call.
        let r = unsafe { d.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) };
        // SAFETY: pipeline creation has returned, so nothing uses the modules any more.
        unsafe {
            d.destroy_shader_module(vs, None);
            if let Some(fs) = fs {
                d.destroy_shader_module(fs, None);
            }
        }
        p.raw = r.map_err(|(_, e)| Error::from_vk("vkCreateGraphicsPipelines", e))?[0];
        ctx.name(p.raw, desc.name);
        Ok(p)
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        let d = self.ctx.device();
        // SAFETY: the GPU is done with the pipeline (ownership rule of `resources`).
        unsafe {
            if self.raw != vk::Pipeline::null() {
                d.destroy_pipeline(self.raw, None);
            }
            if self.layout != vk::PipelineLayout::null() {
                d.destroy_pipeline_layout(self.layout, None);
            }
            d.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// Pipelines built on first use and kept, by key (a pass's shader variant and target
/// formats): the one cache every pass uses. `P` is a pipeline, or a pass's group of them.
pub struct PipelineCache<K, P = Pipeline> {
    map: std::sync::Mutex<std::collections::HashMap<K, std::sync::Arc<P>>>,
}

impl<K, P> Default for PipelineCache<K, P> {
    fn default() -> Self {
        PipelineCache { map: std::sync::Mutex::new(std::collections::HashMap::new()) }
    }
}

impl<K: Eq + std::hash::Hash, P> PipelineCache<K, P> {
    /// The pipeline for `key`, built by `build` the first time it is asked for.
    pub fn get(&self, key: K, build: impl FnOnce() -> Result<std::sync::Arc<P>>) -> Result<std::sync::Arc<P>> {
        let mut map = self.map.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = map.get(&key) {
            return Ok(p.clone());
        }
        let p = build()?;
        map.insert(key, p.clone());
        Ok(p)
    }
}
