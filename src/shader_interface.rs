// Every block the shaders share with the Rust side, written once: each struct here is the
// Rust type that fills a uniform buffer or a push-constant range, and `build.rs` (which
// includes this file) writes its GLSL declaration from the same definition, with each
// member's `layout(offset = …)` taken from `offset_of!`. The shaders `#include` the
// generated files ([`generated_includes`]); none declares these blocks by hand.
//
// So a member moved, added or retyped here moves in GLSL too, and glslang refuses an offset
// that breaks the block's std140/std430 alignment. `tests/root/spirv.rs` reads the compiled
// SPIR-V back and checks every member's offset and every array's stride against these
// structs, so the check is made on both sides.
//
// A member is written `pub name: RustType => "glsl type"` (an array adds its GLSL length,
// `=> "Light" "[MAX_LIGHTS]"`); the GLSL type's size must equal the Rust type's, which a
// const assertion checks.

use crate::shader_constants::MAX_LIGHTS;

/// The size in bytes of a GLSL type as dermis uses it (std140 and std430 agree on these).
const fn glsl_size(ty: &str) -> usize {
    match ty.as_bytes() {
        b"float" | b"int" | b"uint" => 4,
        b"vec2" | b"ivec2" | b"uvec2" => 8,
        b"vec3" | b"ivec3" | b"uvec3" => 12,
        b"vec4" | b"ivec4" | b"uvec4" => 16,
        b"mat4" => 64,
        // A struct of this file: its size is checked through its own members.
        _ => 0,
    }
}

/// The GLSL declaration of one struct or block.
fn declaration(kind: &str, head: &str, instance: &str, members: &[(&str, &str, &str, usize)]) -> String {
    let mut s = String::new();
    if kind == "structure" {
        // GLSL allows no offset qualifiers in a struct: its members follow the block's rules
        // (all of this file's are vec4-aligned), and the SPIR-V test checks them.
        s.push_str(&format!("struct {head} {{\n"));
        for (name, ty, len, _) in members {
            s.push_str(&format!("    {ty} {name}{len};\n"));
        }
        s.push_str("};\n");
    } else {
        s.push_str(&format!("{head} {{\n"));
        for (name, ty, len, offset) in members {
            s.push_str(&format!("    layout(offset = {offset}) {ty} {name}{len};\n"));
        }
        s.push_str(&format!("}} {instance};\n"));
    }
    s
}

macro_rules! interface {
    (@s) => { "" };
    (@s $l:literal) => { $l };
    ($(#[$m:meta])* pub struct $name:ident => $kind:ident $head:literal $($inst:literal)? {
        $( $(#[$fm:meta])* pub $f:ident : $t:ty => $g:literal $($len:literal)? ),* $(,)?
    }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $( $(#[$fm])* pub $f: $t, )*
        }

        impl $name {
            /// Each member: (name, GLSL type, GLSL array length, byte offset).
            pub fn members() -> Vec<(&'static str, &'static str, &'static str, usize)> {
                vec![$( (stringify!($f), $g, interface!(@s $($len)?), core::mem::offset_of!($name, $f)) ),*]
            }

            /// The GLSL declaration `build.rs` writes for this type.
            pub fn glsl() -> String {
                declaration(stringify!($kind), $head, interface!(@s $($inst)?), &Self::members())
            }
        }

        // Scalars and vectors: the GLSL type holds exactly the Rust type's bytes.
        const _: () = {
            $( assert!(glsl_size($g) == 0 || glsl_size($g) == core::mem::size_of::<$t>()); )*
        };
    };
}

interface! {
    /// One light as the shaders see it (`struct Light` of `generated/frame.glsl`).
    #[derive(Default)]
    pub struct GpuLight => structure "Light" {
        /// xyz: direction to the light (w = 0) or position (w = 1, spot).
        pub position: [f32; 4] => "vec4",
        /// rgb: colour × intensity; w: 1 if the shadow map shadows this light.
        pub radiance: [f32; 4] => "vec4",
        /// xyz: spot axis (from the light outward); w: cos(outer half-angle).
        pub spot: [f32; 4] => "vec4",
        /// x: cos(inner half-angle).
        pub spot2: [f32; 4] => "vec4",
    }
}

interface! {
    /// The frame's uniform block (set 0, binding 0 of every shader that includes
    /// `frame.glsl`), filled by [`crate::renderer::uniforms`].
    pub struct FrameUniforms => block "layout(std140, set = 0, binding = 0) uniform FrameUniforms" "frame" {
        /// Camera projection × view.
        pub view_proj: [[f32; 4]; 4] => "mat4",
        /// Key light projection × view, fitted to the mesh's bounding sphere.
        pub shadow_view_proj: [[f32; 4]; 4] => "mat4",
        /// xyz: eye; w: millimetres per mesh unit.
        pub camera_pos: [f32; 4] => "vec4",
        /// x: 1/shadow size, y: one shadow texel (units), z: normal offset (shadow texels),
        /// w: PCF radius (shadow texels).
        pub shadow_params: [f32; 4] => "vec4",
        /// x: back-face test, y: distance test, z: frustum test, w: max distance (units).
        pub cull: [f32; 4] => "vec4",
        /// The lighting's culling margins: x frustum (clip units), y distance (units); the
        /// blur's: z frustum, w distance.
        pub cull_margin: [f32; 4] => "vec4",
        /// x: exposure, y: specular scale, z: rim scale, w: F0.
        pub final_params: [f32; 4] => "vec4",
        /// x: min exponent, y: max exponent.
        pub exponent_range: [f32; 4] => "vec4",
        /// x: light-map size (texels), y: 1 / size, z: PCF grid side, w: the share of a
        /// light-map texel's footprint the shadow lookup averages over.
        pub light_map: [f32; 4] => "vec4",
        /// x: shadow near, y: far, z: 1 if orthographic, w: transmittance scale.
        pub shadow_depth: [f32; 4] => "vec4",
        /// x: light count, y: the key (shadowed) light's index or -1, z: receiver-plane depth
        /// bias on (1) or the grazing-scaled normal offset (0), w: shadows on.
        pub counts: [i32; 4] => "ivec4",
        /// The lights.
        pub lights: [GpuLight; MAX_LIGHTS] => "Light" "[MAX_LIGHTS]",
    }
}

interface! {
    /// Push constants of `blur.frag`.
    #[derive(PartialEq)]
    pub struct BlurPush => block "layout(push_constant) uniform BlurPush" "pc" {
        /// 1 / light-map size.
        pub inv_size: [f32; 2] => "vec2",
        /// Radius (mm) at kernel size 1, for one pass.
        pub radius_mm: f32 => "float",
        /// Millimetres per mesh unit.
        pub mm_per_unit: f32 => "float",
        /// Taps to use from the table.
        pub tap_count: i32 => "int",
        /// Clamp of the radius in texels.
        pub max_radius_texels: f32 => "float",
        /// Radius at texels outside the mesh (no stretch there), where dilation needs to
        /// reach covered neighbours.
        pub gutter_radius_texels: f32 => "float",
    }
}

interface! {
    /// Push constants of `gauss.frag` (the sum-of-Gaussians peer's 1-D passes).
    pub struct GaussPush => block "layout(push_constant) uniform GaussPush" "pc" {
        /// (1, 0) or (0, 1).
        pub dir: [f32; 2] => "vec2",
        /// 1 / light-map size.
        pub inv_size: [f32; 2] => "vec2",
        /// The previous Gaussian's variance at kernel size 1, mm² (0 for the light map).
        pub variance_from: f32 => "float",
        /// Millimetres per mesh unit.
        pub mm_per_unit: f32 => "float",
        /// Taps of the 1-D kernel (odd).
        pub taps: i32 => "int",
        /// Clamp of the radius in texels.
        pub max_radius_texels: f32 => "float",
        /// This Gaussian's variance at kernel size 1, mm².
        pub variance_to: f32 => "float",
    }
}

interface! {
    /// Push constants of `gauss_accumulate.frag`: one Gaussian's weight.
    pub struct WeightPush => block "layout(push_constant) uniform WeightPush" "pc" {
        /// rgb: this Gaussian's weight per channel.
        pub weight: [f32; 4] => "vec4",
    }
}

interface! {
    /// Push constants of `ssss.frag` (the screen-space peer's 1-D passes).
    #[derive(PartialEq)]
    pub struct ScreenPush => block "layout(push_constant) uniform ScreenPush" "pc" {
        /// (1, 0) or (0, 1).
        pub dir: [f32; 2] => "vec2",
        /// 1 / output size.
        pub inv_size: [f32; 2] => "vec2",
        /// Pixels per mesh unit at view depth 1: (height / 2) / tan(fov / 2).
        pub proj_scale: f32 => "float",
        /// Millimetres per mesh unit.
        pub mm_per_unit: f32 => "float",
        /// Taps to use from the table.
        pub tap_count: i32 => "int",
        /// 1: follow-surface (3-D distance) weighting; 0: the screen offset alone.
        pub follow_surface: f32 => "float",
    }
}

interface! {
    /// Push constants of `translucent_shadow.frag`: one caster's absorbance.
    pub struct AbsorbancePush => block "layout(push_constant) uniform AbsorbancePush" "pc" {
        /// rgb: opacity × (1 − colour).
        pub absorbance: [f32; 4] => "vec4",
    }
}

interface! {
    /// Push constants of `inspect.frag` (the viewer's map views).
    pub struct InspectPush => block "layout(push_constant) uniform InspectPush" "pc" {
        /// x, y, size (pixels) of the square the map fills; w: white level.
        pub rect: [f32; 4] => "vec4",
        /// Which map, and how it is drawn.
        pub mode: i32 => "int",
    }
}

interface! {
    /// Push constants of `overlay.frag` (the viewer's text).
    pub struct OverlayPush => block "layout(push_constant) uniform OverlayPush" "pc" {
        /// Top-left pixel of the panel.
        pub origin: [i32; 2] => "ivec2",
        /// Columns of text.
        pub cols: i32 => "int",
        /// Rows of text.
        pub rows: i32 => "int",
        /// Screen pixels per font pixel.
        pub scale: i32 => "int",
    }
}

/// The files `build.rs` generates for the shaders' `#include "generated/…"`: (name, text).
pub fn generated_includes() -> Vec<(&'static str, String)> {
    let head = "// Generated by build.rs from src/shader_interface.rs: edit that file, not this one.\n";
    let file = |decls: &[String]| format!("{head}{}", decls.concat());
    vec![
        ("generated/frame.glsl", file(&[GpuLight::glsl(), FrameUniforms::glsl()])),
        ("generated/blur_push.glsl", file(&[BlurPush::glsl()])),
        ("generated/gauss_push.glsl", file(&[GaussPush::glsl()])),
        ("generated/weight_push.glsl", file(&[WeightPush::glsl()])),
        ("generated/screen_push.glsl", file(&[ScreenPush::glsl()])),
        ("generated/absorbance_push.glsl", file(&[AbsorbancePush::glsl()])),
        ("generated/inspect_push.glsl", file(&[InspectPush::glsl()])),
        ("generated/overlay_push.glsl", file(&[OverlayPush::glsl()])),
    ]
}
