//! The wgpu host's plumbing (shared by `examples/wgpu_host/main.rs` and
//! `tests/root/wgpu_host.rs`, beside `host.rs`): a logger that catches every validation
//! message, a poll for wgpu's ready futures, and wgpu's own shaders.

use std::sync::{Arc, Mutex, OnceLock};

// --- Catching every message ------------------------------------------------------------

/// wgpu-hal logs the validation layer's messages through `log`; dermis's messenger does too.
struct Capture;

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            let msg = format!("[{} {}] {}", r.level(), r.target(), r.args());
            eprintln!("{msg}");
            LOG.lock().unwrap_or_else(|e| e.into_inner()).push(msg);
        }
    }
    fn flush(&self) {}
}

pub fn take_log() -> Vec<String> {
    std::mem::take(&mut *LOG.lock().unwrap_or_else(|e| e.into_inner()))
}

/// One run at a time per process: the log is global.
pub static RUNS: Mutex<()> = Mutex::new(());

pub fn install_logger() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        if log::set_logger(&Capture).is_ok() {
            log::set_max_level(log::LevelFilter::Warn);
        }
    });
}

/// Polls a future that wgpu's native backend has already resolved (no executor needed).
pub fn ready<F: std::future::Future>(f: F) -> F::Output {
    struct Noop;
    impl std::task::Wake for Noop {
        fn wake(self: Arc<Self>) {}
    }
    let waker = std::task::Waker::from(Arc::new(Noop));
    let mut f = std::pin::pin!(f);
    let mut cx = std::task::Context::from_waker(&waker);
    match f.as_mut().poll(&mut cx) {
        std::task::Poll::Ready(v) => v,
        std::task::Poll::Pending => panic!("wgpu's native future was not ready"),
    }
}

// --- wgpu's own drawing ------------------------------------------------------------------

pub const SCENERY: &str = r#"
struct U { view_proj: mat4x4<f32>, params: vec4<f32> }  // params: y floor height, z half-size
@group(0) @binding(0) var<uniform> u: U;
struct V { @builtin(position) pos: vec4<f32>, @location(0) p: vec3<f32>, @location(1) @interpolate(flat) kind: u32 }
@vertex fn vs(@builtin(vertex_index) i: u32, @builtin(instance_index) kind: u32) -> V {
    let c = vec2<f32>(select(-1.0, 1.0, i == 1u || i == 2u || i == 4u), select(-1.0, 1.0, i >= 2u && i <= 4u));
    var v: V;
    v.kind = kind;
    if kind == 0u {
        // Background: a quad at the far plane.
        v.p = vec3<f32>(c, 0.0);
        v.pos = vec4<f32>(c, 0.9999, 1.0);
    } else {
        // Floor: dermis's camera is Vulkan's (y down in NDC); wgpu's clip space has y up.
        v.p = vec3<f32>(c.x * u.params.z, u.params.y, c.y * u.params.z);
        v.pos = u.view_proj * vec4<f32>(v.p, 1.0);
        v.pos.y = -v.pos.y;
    }
    return v;
}
@fragment fn fs(v: V) -> @location(0) vec4<f32> {
    if v.kind == 0u {
        return vec4<f32>(mix(vec3<f32>(0.08, 0.09, 0.12), vec3<f32>(0.32, 0.36, 0.45), v.p.y * 0.5 + 0.5), 1.0);
    }
    let cell = floor(v.p.xz);
    let check = (i32(cell.x) + i32(cell.y)) & 1;
    return vec4<f32>(mix(vec3<f32>(0.22, 0.2, 0.18), vec3<f32>(0.42, 0.4, 0.36), f32(check)), 1.0);
}
"#;

/// The post pass: the frame copied texel for texel, with the UI panel `rect` (x0, y0, x1,
/// y1) tinted half-way to `color`.
pub fn post_shader(rect: [u32; 4], color: [f32; 3]) -> String {
    let [x0, y0, x1, y1] = rect;
    let [r, g, b] = color;
    format!(
        r#"
@group(0) @binding(0) var frame: texture_2d<f32>;
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}}
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {{
    // Texel-exact: the panel is the only change.
    let c = textureLoad(frame, vec2<i32>(p.xy), 0);
    let inside = p.x >= {x0}.0 && p.x < {x1}.0 && p.y >= {y0}.0 && p.y < {y1}.0;
    return select(c, vec4<f32>(mix(c.rgb, vec3<f32>({r:?}, {g:?}, {b:?}), 0.5), 1.0), inside);
}}
"#
    )
}

/// A WGSL module, handed to wgpu as naga IR. With `InstanceFlags::DEBUG`, WGSL source makes
/// wgpu embed it in the SPIR-V under `OpSource` language 10 (WGSL, SPIR-V 1.6 rev. 3), which
/// the validation layer of Debian bookworm (1.3.239) rejects as "Invalid source language
/// operand: 10"; naga IR carries no source, so the module is the same without that debug info.
pub fn shader(device: &wgpu::Device, label: &str, wgsl: &str) -> wgpu::ShaderModule {
    let module =
        wgpu::naga::front::wgsl::parse_str(wgsl).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(wgsl)));
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
    })
}
