//! `dermis view`: an interactive window (the `dermis-viewer` crate). A client of the embedding
//! API like any engine: it owns the window, the swapchain ([`dermis::gpu::present`]), the
//! command buffers and fences, and records dermis's frame with [`Renderer::record`] into
//! the swapchain image, then the map view and the text overlay.
//!
//! Controls: left drag orbits, the wheel zooms, right drag or the arrow keys move the key
//! light, 1–8 switch the effects, P cycles the quality preset, M the full-screen map, O spins
//! the camera, L turns the light by itself, H hides the text, F12 (or C) writes a
//! screenshot, R resets, Esc quits.

#![warn(missing_docs)]
#![forbid(unsafe_code)]
pub mod controls;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

pub use controls::{Action, Effect, ViewState};
use dermis::error::{Error, Result};
use dermis::gpu::present::{self, Frame, PresentDesc, Presenter};
use dermis::gpu::{vk, Access, Attachment, Context, ContextDesc};
use dermis::passes::overlay::OverlayPass;
use dermis::passes::DEPTH_FORMAT;
use dermis::renderer::{save_png_atomic, FrameTimings, HostFrame, HostTarget, Renderer, CLEAR_COLOR};
use dermis::scene::Scene;

/// Frames in flight.
const FRAMES: usize = 2;
/// How often the culled fraction is read back (it waits for the GPU).
const CULL_READ_EVERY: Duration = Duration::from_millis(500);

/// How to run the viewer.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    /// Window size in pixels.
    pub size: [u32; 2],
    /// Wait for vertical blank.
    pub vsync: bool,
    /// Keys pressed before the first frame (names as in [`Action::from_key`]).
    pub keys: Vec<String>,
    /// Write a screenshot after this many frames and exit.
    pub screenshot_after: Option<u32>,
    /// Exit after this many frames (prints the frame rate).
    pub frames: Option<u32>,
    /// Where screenshots go: this file for `--screenshot-after`, else numbered files beside it.
    pub screenshot: PathBuf,
    /// Ask the window system for this size after this many frames (tests the swapchain rebuild).
    pub resize_after: Option<(u32, [u32; 2])>,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        ViewerOptions {
            size: [1024, 768],
            vsync: false,
            keys: vec![],
            screenshot_after: None,
            frames: None,
            screenshot: PathBuf::from("dermis-view.png"),
            resize_after: None,
        }
    }
}

/// What the viewer saw, returned when it closes.
#[derive(Clone, Debug, Default)]
pub struct ViewerReport {
    /// Frames presented.
    pub frames: u32,
    /// Wall-clock seconds from the end of the first frame's GPU work to the end of the last's.
    pub seconds: f64,
    /// Mean GPU milliseconds per frame (from the timestamps; every frame, the first included).
    pub gpu_ms: f64,
    /// Light-map size in use at the end.
    pub light_map: u32,
    /// Swapchain builds (1 + rebuilds on resize or out-of-date).
    pub swapchain_builds: u32,
    /// Screenshots written.
    pub screenshots: Vec<PathBuf>,
    /// Validation messages seen (empty when validation is off or clean).
    pub validation: Vec<String>,
    /// The device's name.
    pub device: String,
    /// The process's resident set in bytes after frame 1 and every `MEMORY_EVERY` frames,
    /// and after the last frame: (frame, bytes). Long runs show growth here.
    pub memory: Vec<(u32, u64)>,
}

/// Frames between two resident-set samples in [`ViewerReport::memory`].
pub const MEMORY_EVERY: u32 = 50;

impl ViewerReport {
    /// Frames per second over the run (the first frame, with its pipeline builds, excluded).
    pub fn fps(&self) -> f64 {
        if self.frames > 1 && self.seconds > 0.0 {
            (self.frames - 1) as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Opens a window on `scene` and runs until it is closed (or the options end it).
pub fn run(scene: Scene, opts: ViewerOptions) -> Result<ViewerReport> {
    let event_loop = EventLoop::new().map_err(|e| Error::Unsupported(format!("window system: {e}")))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App { opts, scene: Some(scene), running: None, error: None, report: ViewerReport::default() };
    event_loop.run_app(&mut app).map_err(|e| Error::Unsupported(format!("event loop: {e}")))?;
    if let Some(e) = app.error {
        return Err(e);
    }
    let mut report = app.report;
    if let Some(r) = app.running.take() {
        let log = r.ctx.validation_log();
        report.device = r.ctx.device_name();
        // Drop everything (the presenter waits for the GPU first), then read what the
        // validation layer and the leak check said, shutdown included.
        drop(r);
        report.validation.extend(log.take());
    }
    Ok(report)
}

struct App {
    opts: ViewerOptions,
    scene: Option<Scene>,
    running: Option<Running>,
    error: Option<Error>,
    report: ViewerReport,
}

/// Drops in field order: the presenter (which waits for the GPU) before what frames use.
struct Running {
    presenter: Presenter,
    renderer: Renderer,
    overlay: OverlayPass,
    ctx: Context,
    window: Arc<Window>,
    view: ViewState,
    /// Whether each slot has a frame whose timings can be read.
    recorded: [bool; FRAMES],
    timings: Option<FrameTimings>,
    culled: Option<(Instant, dermis::renderer::CullCounts)>,
    caption: Option<String>,
    fps: Fps,
    frames: u32,
    first_frame: Option<Instant>,
    gpu_ms_sum: f64,
    gpu_ms_n: u32,
    capture_next: bool,
    shots: u32,
    drag: Drag,
    cursor: (f64, f64),
}

#[derive(Default)]
struct Drag {
    orbit: bool,
    light: bool,
}

/// Frame rate over the last second.
struct Fps {
    window_start: Instant,
    count: u32,
    value: f64,
}

impl App {
    fn start(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let scene = self.scene.take().expect("started once");
        let attrs = Window::default_attributes()
            .with_title("dermis")
            .with_inner_size(PhysicalSize::new(self.opts.size[0], self.opts.size[1]));
        let window = Arc::new(el.create_window(attrs).map_err(|e| Error::Unsupported(format!("window: {e}")))?);
        let desc = ContextDesc {
            instance_extensions: present::surface_instance_extensions(el)?,
            present: true,
            ..ContextDesc::default()
        };
        let ctx = Context::new(&desc)?;
        let size = window.inner_size();
        let presenter = Presenter::new(
            &ctx,
            window.clone(),
            [size.width, size.height],
            PresentDesc { frames_in_flight: FRAMES, vsync: self.opts.vsync, depth_format: DEPTH_FORMAT },
        )?;
        let renderer = Renderer::with_slots(&ctx, &scene, FRAMES)?;
        let overlay = OverlayPass::new(&ctx, FRAMES, 120, 24)?;
        let mut view = ViewState::new(scene);
        for k in self.opts.keys.iter().filter(|k| !k.trim().is_empty()) {
            let a = Action::from_key(k).ok_or_else(|| Error::invalid("--keys", format!("unknown key '{k}'")))?;
            view.apply(a);
        }
        let now = Instant::now();
        self.running = Some(Running {
            presenter,
            renderer,
            overlay,
            ctx,
            window,
            view,
            recorded: [false; FRAMES],
            timings: None,
            culled: None,
            caption: None,
            fps: Fps { window_start: now, count: 0, value: 0.0 },
            frames: 0,
            first_frame: None,
            gpu_ms_sum: 0.0,
            gpu_ms_n: 0,
            capture_next: false,
            shots: 0,
            drag: Drag::default(),
            cursor: (0.0, 0.0),
        });
        Ok(())
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: Error) {
        self.error.get_or_insert(e);
        el.exit();
    }

    /// Renders and presents one frame. Returns false when the viewer should close.
    fn frame(&mut self) -> Result<bool> {
        let opts = &self.opts;
        let r = self.running.as_mut().expect("running");
        if let Some((at, size)) = opts.resize_after {
            if r.frames == at {
                let _ = r.window.request_inner_size(PhysicalSize::new(size[0], size[1]));
            }
        }
        let Some(frame) = r.presenter.begin_frame()? else {
            // Minimised, or the swapchain is being rebuilt: don't spin on redraws.
            std::thread::sleep(Duration::from_millis(10));
            return Ok(true);
        };
        if r.recorded[frame.slot()] {
            // This slot's last frame has finished: its timestamps are ready.
            let t = r.renderer.timings(frame.slot())?;
            r.gpu_ms_sum += t.total_ms();
            r.gpu_ms_n += 1;
            r.timings = Some(t);
        }
        r.view.tick();
        let want_shot = opts.screenshot_after.is_some_and(|n| r.frames + 1 == n);
        let capture = r.capture_next || want_shot;
        r.capture_next = false;
        let plan = r.record(&frame)?;
        let slot = frame.slot();
        r.presenter.end_frame(frame, capture)?;
        r.recorded[slot] = true;
        r.frames += 1;
        if r.frames == 1 {
            // The run's clock starts when the first frame (pipeline builds, the first full
            // light map) has finished on the GPU, not when it was submitted.
            r.ctx.wait_idle()?;
            r.first_frame = Some(Instant::now());
        }
        let now = Instant::now();
        r.fps.count += 1;
        let span = now - r.fps.window_start;
        if span >= Duration::from_secs(1) {
            r.fps.value = r.fps.count as f64 / span.as_secs_f64();
            (r.fps.window_start, r.fps.count) = (now, 0);
        }
        // The readback waits for this frame, so it runs only when the culling depth is new
        // (a relit frame with a culled blur), and at most every CULL_READ_EVERY.
        if plan.lighting && plan.cull_blur() && r.culled.is_none_or(|(at, _)| now - at >= CULL_READ_EVERY) {
            r.culled = Some((now, r.renderer.cull_counts()?));
        }
        if capture {
            if let Some(shot) = r.presenter.take_capture()? {
                let path = if want_shot {
                    opts.screenshot.clone()
                } else {
                    r.shots += 1;
                    numbered(&opts.screenshot, r.shots)
                };
                save_png_atomic(&path, shot.width, shot.height, image::ColorType::Rgba8, &shot.rgba)?;
                println!("screenshot: {} ({}x{})", path.display(), shot.width, shot.height);
                self.report.screenshots.push(path);
            } else {
                eprintln!("dermis view: this surface does not allow reading its images back; no screenshot");
            }
        }
        let done = opts.screenshot_after.is_some_and(|n| r.frames >= n) || opts.frames.is_some_and(|n| r.frames >= n);
        let end = if done {
            // The clock stops when the last frame is done, and the frames still in flight
            // count in the mean GPU time.
            r.ctx.wait_idle()?;
            for slot in (0..FRAMES).filter(|s| r.recorded[*s]) {
                r.gpu_ms_sum += r.renderer.timings(slot)?.total_ms();
                r.gpu_ms_n += 1;
            }
            Instant::now()
        } else {
            now
        };
        if r.frames == 1 || r.frames % MEMORY_EVERY == 0 || done {
            if let Some(rss) = dermis_lab::process::resident_set_bytes() {
                if self.report.memory.last().map(|m| m.0) != Some(r.frames) {
                    self.report.memory.push((r.frames, rss));
                }
            }
        }
        self.report.frames = r.frames;
        self.report.seconds = r.first_frame.map(|t| (end - t).as_secs_f64()).unwrap_or(0.0);
        self.report.gpu_ms = if r.gpu_ms_n > 0 { r.gpu_ms_sum / r.gpu_ms_n as f64 } else { 0.0 };
        self.report.light_map = r.view.scene.quality.light_map;
        self.report.swapchain_builds = r.presenter.rebuilds();
        Ok(!done)
    }
}

fn numbered(base: &std::path::Path, n: u32) -> PathBuf {
    let stem = base.file_stem().and_then(|s| s.to_str()).unwrap_or("dermis-view");
    base.with_file_name(format!("{stem}-{n:03}.png"))
}

impl Running {
    /// Records dermis's frame, the map view and the text into `frame`'s command buffer.
    fn record(&mut self, frame: &Frame) -> Result<dermis::renderer::FramePlan> {
        let target = HostTarget::new(*frame.color(), *frame.depth())?
            .color_uses(Access::Acquired, Access::ColorAttachment)
            .depth_uses(Access::Discard, Access::DepthAttachment)
            .clear(Some(CLEAR_COLOR));
        let cmd = self.presenter.cmd(frame);
        let scene = &self.view.scene;
        let plan = self.renderer.record(
            &cmd,
            &HostFrame { scene, options: self.view.options(), slot: frame.slot(), target, camera: None },
        )?;
        self.caption = match self.view.map {
            Some(m) => Some(self.renderer.record_map_view(
                &cmd,
                m,
                scene,
                &target.color_uses(Access::ColorAttachment, Access::ColorAttachment),
            )?),
            None => None,
        };
        if self.view.hud {
            let scale = if frame.extent().width >= 1800 { 2 } else { 1 };
            let lines = self.hud(&plan, frame.extent(), scale);
            self.overlay.record(&cmd, frame.slot(), &lines, Attachment::Host(frame.color()), scale)?;
        }
        Ok(plan)
    }

    fn hud(&self, plan: &dermis::renderer::FramePlan, extent: vk::Extent2D, scale: u32) -> Vec<String> {
        let q = &self.view.scene.quality;
        let t = &self.view.toggles;
        let on = |b: bool| if b { "on" } else { "off" };
        let run = |b: bool| if b { "run" } else { "skip" };
        let mut lines = vec![
            format!("dermis | {} | {}x{}", self.ctx.device_name(), extent.width, extent.height),
            format!(
                "{} | light map {}^2 | shadow map {}^2",
                if self.fps.value > 0.0 { format!("{:.1} fps", self.fps.value) } else { "fps: measuring".into() },
                q.light_map,
                q.shadow_map
            ),
        ];
        match &self.timings {
            Some(tm) => {
                let passes: Vec<String> = tm.passes.iter().map(|(n, ms)| format!("{n} {ms:.2}")).collect();
                lines.push(format!("GPU {:.2} ms = {}", tm.total_ms(), passes.join(" + ")));
            }
            None => lines.push("GPU ms: waiting for the first frame".into()),
        }
        lines.push(format!(
            "plan: shadow {} | translucent_shadow {} | lighting {} | blur x{}{} | {}",
            run(plan.shadow),
            run(plan.translucent_shadow),
            run(plan.lighting),
            plan.blur_passes(),
            match plan.texture_skip {
                dermis::renderer::TextureSkip::Culled => " culled",
                dermis::renderer::TextureSkip::Gutter => " (gutter skipped)",
                dermis::renderer::TextureSkip::Nothing => "",
            },
            if plan.draw { "draw" } else { "clear only" }
        ));
        lines.extend(plan.reasons.iter().take(3).map(|r| format!("  - {r}")));
        lines.push(match (q.culling, self.culled) {
            (true, Some((_, c))) => format!(
                "early-Z: the last culled frame skipped {:.1}% of the covered texels in the lighting, {:.1}% in each \
                 blur pass",
                c.culled_fraction() * 100.0,
                // Read after a culled frame, which draws the blur's depth.
                c.culled_blur_fraction().unwrap_or(f64::NAN) * 100.0
            ),
            (true, None) => "early-Z: on (no culled blur yet)".into(),
            (false, _) => "early-Z: off".into(),
        });
        lines.push(format!(
            "preset {}: {} | view: {}",
            self.view.preset_name(),
            if q.diffusion == dermis::scene::Diffusion::Screen {
                format!("screen-space diffusion, {} taps x 2 passes", q.screen_taps)
            } else {
                format!("{:?} kernel, {} taps x {} passes", q.kernel, q.blur_taps, q.blur_passes)
            },
            self.caption.as_deref().unwrap_or("final image")
        ));
        lines.push(format!(
            "1 shadows {}  2 translucent {}  3 blur {}  4 dilate {:?}",
            on(t.shadows),
            on(t.translucent_shadow),
            on(t.blur),
            t.dilate
        ));
        lines.push(format!(
            "5 early-Z {}  6 specular {}  7 rim {}  8 transmittance {}",
            on(t.culling),
            on(t.specular),
            on(t.rim),
            on(t.transmittance)
        ));
        lines.push("drag orbit | wheel zoom | right-drag, arrows: light | P preset | D diffusion | M map".into());
        lines.push("O spin camera | L spin light | H text | F12 screenshot | R reset | Esc quit".into());
        let cols = (extent.width / (8 * scale.max(1))).saturating_sub(2).clamp(16, 120) as usize;
        lines.iter().flat_map(|l| wrap(l, cols)).collect()
    }
}

/// Breaks `line` at spaces into lines of at most `width` characters; continuations are
/// indented past the line's own indentation.
fn wrap(line: &str, width: usize) -> Vec<String> {
    let body = line.trim_start();
    let indent = " ".repeat(line.len() - body.len());
    let mut out = vec![];
    let mut cur = indent.clone();
    let mut fresh = true;
    for word in body.split(' ') {
        if !fresh && cur.chars().count() + 1 + word.chars().count() > width {
            out.push(std::mem::replace(&mut cur, format!("{indent}    ")));
            fresh = true;
        }
        if !fresh {
            cur.push(' ');
        }
        cur.push_str(word);
        fresh = false;
    }
    out.push(cur);
    out.into_iter().map(|l| l.chars().take(width).collect()).collect()
}

/// The name [`Action::from_key`] knows a winit key by.
fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Character(s) => Some(s.to_string()),
        Key::Named(n) => Some(
            match n {
                NamedKey::ArrowLeft => "left",
                NamedKey::ArrowRight => "right",
                NamedKey::ArrowUp => "up",
                NamedKey::ArrowDown => "down",
                NamedKey::Space => "space",
                NamedKey::Escape => "escape",
                NamedKey::Tab => "tab",
                NamedKey::F12 => "f12",
                _ => return None,
            }
            .to_string(),
        ),
        _ => None,
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.running.is_none() && self.error.is_none() {
            if let Err(e) = self.start(el) {
                self.fail(el, e);
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else { return };
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(s) => r.presenter.resize([s.width, s.height]),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                let action = key_name(&event.logical_key).and_then(|k| Action::from_key(&k));
                match action {
                    Some(Action::Quit) => el.exit(),
                    Some(Action::Screenshot) => r.capture_next = true,
                    Some(a) => {
                        r.view.apply(a);
                    }
                    None => {}
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => r.drag.orbit = down,
                    MouseButton::Right => r.drag.light = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (dx, dy) = (position.x - r.cursor.0, position.y - r.cursor.1);
                r.cursor = (position.x, position.y);
                let k = 0.01f32;
                if r.drag.orbit {
                    r.view.apply(Action::Orbit(-dx as f32 * k, dy as f32 * k));
                }
                if r.drag.light {
                    r.view.apply(Action::MoveLight(dx as f32 * k, -dy as f32 * k));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                log::debug!("wheel {delta:?}: zoom by {}", 0.9f32.powf(lines));
                r.view.apply(Action::Zoom(0.9f32.powf(lines)));
            }
            WindowEvent::RedrawRequested => match self.frame() {
                Ok(true) => {}
                Ok(false) => el.exit(),
                Err(e) => self.fail(el, e),
            },
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn wrap_keeps_every_word_within_the_width() {
        let line = "  - only the camera moved: reuse the shadow map; redo lighting (culling depth) and blur";
        let lines = super::wrap(line, 30);
        assert!(lines.len() > 1 && lines.iter().all(|l| l.chars().count() <= 30), "{lines:?}");
        assert!(lines[0].starts_with("  - only") && lines[1].starts_with("      "), "{lines:?}");
        let words: Vec<&str> = lines.iter().flat_map(|l| l.split_whitespace()).collect();
        assert_eq!(words, line.split_whitespace().collect::<Vec<_>>());
        assert_eq!(super::wrap("short", 30), ["short"]);
    }
}
