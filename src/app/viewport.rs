//! The 3D viewport: the renderer draws into the app's own texture (MSAA + depth), egui shows it
//! as an image, and mouse input orbits, pans, zooms, selects, drags (freely on the plane facing
//! the camera or along a held world axis) and resizes.
//!
//! Rendering into an own texture works both in a window and in `egui_kittest`, whose egui pass
//! has no depth attachment. GPU failures are shown in the viewport and logged once; they never
//! panic.

use super::picking::{axis_parameter, pick, Pick};
use crate::render::{
    ray_plane_intersection, Camera, DrawScene, OffscreenTarget, Ray, RenderTargets, RenderedImage,
    Renderer,
};
use eframe::egui;
use eframe::egui_wgpu::{self, wgpu};
use glam::{Vec2, Vec3};

/// MSAA samples of the 3D view on a GPU. A software adapter (lavapipe, llvmpipe) renders
/// inside `queue.submit` on the UI thread's time, where 4x MSAA costs several ms a frame: it
/// gets 1 sample.
const SAMPLES: u32 = 4;

/// The sample count for the adapter behind `rs`.
fn sample_count(rs: &egui_wgpu::RenderState) -> u32 {
    if rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu {
        1
    } else {
        SAMPLES
    }
}

/// Orbit speed (rad per point dragged).
const ORBIT_RAD_PER_POINT: f32 = 0.008;

/// What the user did to the scene in the viewport this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewportAction {
    /// A click selected this (or nothing: a click on empty space).
    Select(Option<Pick>),
    /// The dragged thing should now be at `position` (its centre, world m).
    Move {
        /// What is dragged.
        pick: Pick,
        /// New position (world, m).
        position: [f64; 3],
    },
    /// Shift+wheel over the selected obstacle: scale it by `factor`.
    ScaleObstacle {
        /// Obstacle index.
        index: usize,
        /// Size factor (> 0).
        factor: f64,
    },
}

struct Gpu {
    renderer: Renderer,
    targets: RenderTargets,
    texture_id: egui::TextureId,
    /// What the texture shows now: a frame with the same scene and camera is not drawn again.
    shown: Option<(DrawScene, Camera)>,
}

/// A drag of a handle, marker or obstacle. The drag runs in modes (free on the plane facing the
/// camera, or along one world axis); each mode starts from where the thing was when it began.
struct Drag {
    pick: Pick,
    /// Normal of the drag plane (the camera's forward when the drag began).
    normal: Vec3,
    /// World axis the motion is held to (0, 1, 2 for x, y, z), if any.
    axis: Option<usize>,
    /// Position of the dragged thing when the current mode began.
    base: Vec3,
    /// Grab offset on the plane (free mode) or along the axis (axis mode, in `.x`).
    grab: Vec3,
    /// Position last asked for.
    last: Vec3,
}

const AXES: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];

impl Drag {
    /// Starts a mode (free or along `axis`) from the last position under `ray`.
    fn begin_mode(&mut self, axis: Option<usize>, ray: &Ray) -> bool {
        self.axis = axis;
        self.base = self.last;
        match axis {
            None => match ray_plane_intersection(ray, self.base, self.normal) {
                Some((_, hit)) => self.grab = hit - self.base,
                None => return false,
            },
            Some(a) => match axis_parameter(ray, self.base, AXES[a]) {
                Some(s) => self.grab = Vec3::new(s, 0.0, 0.0),
                None => return false,
            },
        }
        true
    }

    /// Where the thing goes for `ray` in the current mode.
    fn update(&mut self, ray: &Ray) -> Option<Vec3> {
        let position = match self.axis {
            None => ray_plane_intersection(ray, self.base, self.normal)
                .map(|(_, hit)| hit - self.grab)?,
            Some(a) => {
                let s = axis_parameter(ray, self.base, AXES[a])?;
                self.base + AXES[a] * (s - self.grab.x)
            }
        };
        self.last = position;
        Some(position)
    }
}

/// The 3D view and its camera.
pub struct Viewport {
    gpu: Option<Gpu>,
    error: Option<String>,
    /// The orbit camera.
    pub camera: Camera,
    framed: bool,
    drag: Option<Drag>,
    /// What is under the pointer, if anything.
    pub hovered: Option<Pick>,
    /// The view's size in points and where it was on screen last frame.
    rect: egui::Rect,
    size_px: [u32; 2],
    /// Time of the last render's prepare, encode and submit (ms).
    pub render_ms: [f64; 3],
}

impl Default for Viewport {
    fn default() -> Self {
        Self::new()
    }
}

impl Viewport {
    /// A viewport that frames the scene on its first frame.
    pub fn new() -> Self {
        Self {
            gpu: None,
            error: None,
            camera: Camera::default(),
            framed: false,
            drag: None,
            hovered: None,
            rect: egui::Rect::NOTHING,
            size_px: [0, 0],
            render_ms: [0.0; 3],
        }
    }

    /// Frames the scene again on the next frame.
    pub fn reframe(&mut self) {
        self.framed = false;
    }

    /// The GPU error that stopped rendering, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Where the view was on screen last frame (points).
    pub fn rect(&self) -> egui::Rect {
        self.rect
    }

    /// The screen position (points) where `world` appears in the view, if in front of the eye.
    pub fn screen_position(&self, world: Vec3) -> Option<egui::Pos2> {
        let size = Vec2::new(self.rect.width(), self.rect.height());
        let p = self.camera.project(world, size)?;
        Some(self.rect.min + egui::vec2(p.x, p.y))
    }

    /// Whether a drag is in progress.
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Draws `scene` into the available space and handles mouse input. `selected` is the
    /// editor's selection (Shift+wheel resizes a selected obstacle); interior control handles
    /// are picked only when `points_editable`.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        render_state: Option<&egui_wgpu::RenderState>,
        scene: &DrawScene,
        selected: Option<Pick>,
        points_editable: bool,
    ) -> Option<ViewportAction> {
        let size_points = ui.available_size().max(egui::vec2(16.0, 16.0));
        let ppp = ui.ctx().pixels_per_point();
        let size_px = [
            ((size_points.x * ppp).round() as u32).max(1),
            ((size_points.y * ppp).round() as u32).max(1),
        ];
        self.size_px = size_px;
        let viewport = Vec2::new(size_points.x, size_points.y);
        if !self.framed {
            self.camera.frame_bounds(
                scene.workspace_min,
                scene.workspace_max,
                viewport.x / viewport.y,
            );
            self.framed = true;
        }
        let texture = match render_state {
            Some(rs) => self.render(rs, scene, size_px),
            None => None,
        };
        let response = match texture {
            Some(id) => ui.add(
                egui::Image::new(egui::load::SizedTexture::new(id, size_points))
                    .sense(egui::Sense::click_and_drag()),
            ),
            None => {
                let (rect, response) =
                    ui.allocate_exact_size(size_points, egui::Sense::click_and_drag());
                let text = self
                    .error
                    .clone()
                    .unwrap_or_else(|| "no GPU: the 3D view is unavailable".to_owned());
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(14.0),
                    ui.visuals().error_fg_color,
                );
                response
            }
        };
        self.rect = response.rect;
        if let Some(axis) = self.drag.as_ref().and_then(|d| d.axis) {
            ui.painter().text(
                response.rect.left_top() + egui::vec2(8.0, 8.0),
                egui::Align2::LEFT_TOP,
                format!("along {}", ["x", "y", "z"][axis]),
                egui::FontId::proportional(14.0),
                ui.visuals().strong_text_color(),
            );
        }
        self.input(ui, &response, scene, viewport, selected, points_editable)
    }

    fn input(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        scene: &DrawScene,
        viewport: Vec2,
        selected: Option<Pick>,
        points_editable: bool,
    ) -> Option<ViewportAction> {
        let rect = response.rect;
        let local = |p: egui::Pos2| Vec2::new(p.x - rect.min.x, p.y - rect.min.y);
        let pointer = response
            .hover_pos()
            .or_else(|| response.interact_pointer_pos())
            .map(local);
        let camera = self.camera;
        let ray_at = |p: Vec2| camera.world_from_pixel_ray(p, viewport);
        self.hovered = pointer.and_then(|p| pick(scene, &ray_at(p), points_editable));
        let mut action = None;

        if response.hovered() {
            // Shift+wheel resizes at once (unsmoothed, so that nothing is left to zoom with
            // once Shift is released); the plain wheel zooms smoothly.
            let (smooth, raw, shift) = ui.input(|i| {
                let raw: f32 = i
                    .events
                    .iter()
                    .filter_map(|e| match e {
                        egui::Event::MouseWheel { unit, delta, .. } => {
                            let per_unit = match unit {
                                egui::MouseWheelUnit::Point => 1.0,
                                egui::MouseWheelUnit::Line => 40.0,
                                egui::MouseWheelUnit::Page => 400.0,
                            };
                            Some((delta.x + delta.y) * per_unit)
                        }
                        _ => None,
                    })
                    .sum();
                let s = i.smooth_scroll_delta;
                (s.x + s.y, raw, i.modifiers.shift)
            });
            match selected {
                Some(Pick::Obstacle(index)) if shift && raw != 0.0 => {
                    action = Some(ViewportAction::ScaleObstacle {
                        index,
                        factor: f64::from((raw * 0.002).exp()),
                    });
                }
                _ if !shift && smooth != 0.0 => self.camera.zoom((-smooth * 0.002).exp()),
                _ => {}
            }
        }
        if response.clicked_by(egui::PointerButton::Primary) {
            action = Some(ViewportAction::Select(self.hovered));
        }
        if response.drag_started_by(egui::PointerButton::Primary) {
            let press = ui.input(|i| i.pointer.press_origin()).map(local);
            self.drag = press.and_then(|p| {
                let ray = ray_at(p);
                let picked = pick(scene, &ray, points_editable)?;
                let position = picked.position(scene)?;
                let mut drag = Drag {
                    pick: picked,
                    normal: self.camera.forward(),
                    axis: None,
                    base: position,
                    grab: Vec3::ZERO,
                    last: position,
                };
                drag.begin_mode(held_axis(ui), &ray).then_some(drag)
            });
            if let Some(drag) = &self.drag {
                action = Some(ViewportAction::Select(Some(drag.pick)));
            }
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            let axis = held_axis(ui);
            match (self.drag.as_mut(), pointer) {
                (Some(drag), Some(p)) => {
                    let ray = self.camera.world_from_pixel_ray(p, viewport);
                    if axis != drag.axis && !drag.begin_mode(axis, &ray) {
                        drag.axis = None;
                    }
                    if let Some(hit) = drag.update(&ray) {
                        action = Some(ViewportAction::Move {
                            pick: drag.pick,
                            position: [f64::from(hit.x), f64::from(hit.y), f64::from(hit.z)],
                        });
                    }
                }
                (Some(_), None) => {}
                (None, _) => {
                    let d = response.drag_delta();
                    self.camera
                        .orbit(-d.x * ORBIT_RAD_PER_POINT, d.y * ORBIT_RAD_PER_POINT);
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let d = response.drag_delta();
            self.camera.pan(Vec2::new(d.x, d.y), viewport);
        }
        if response.drag_stopped() {
            self.drag = None;
        }
        if response.double_clicked() {
            self.reframe();
        }
        action
    }

    /// Renders `scene` off screen at the view's size and camera (for a screenshot).
    ///
    /// # Errors
    /// Before the first frame, or on a GPU error.
    pub fn capture(
        &mut self,
        rs: &egui_wgpu::RenderState,
        scene: &DrawScene,
    ) -> Result<RenderedImage, String> {
        let [width, height] = self.size_px;
        if width == 0 || height == 0 {
            return Err("the 3D view has not been shown yet".to_owned());
        }
        let Some(gpu) = self.gpu.as_mut() else {
            return Err("the 3D view has no GPU renderer".to_owned());
        };
        let target = OffscreenTarget::new(&rs.device, width, height, gpu.renderer.sample_count())
            .map_err(|e| format!("screenshot: {e}"))?;
        // The renderer's buffers now hold the screenshot's frame: draw the view again.
        gpu.shown = None;
        target
            .render(
                &rs.device,
                &rs.queue,
                &mut gpu.renderer,
                scene,
                &self.camera,
            )
            .map_err(|e| format!("screenshot: {e}"))
    }

    /// Renders into the own texture (created or resized as needed); `None` after a GPU error.
    fn render(
        &mut self,
        rs: &egui_wgpu::RenderState,
        scene: &DrawScene,
        size_px: [u32; 2],
    ) -> Option<egui::TextureId> {
        if self.error.is_some() {
            return None;
        }
        let format = wgpu::TextureFormat::Rgba8UnormSrgb;
        let samples = sample_count(rs);
        let needs_targets = self
            .gpu
            .as_ref()
            .is_none_or(|g| g.targets.size() != size_px);
        if needs_targets {
            let targets =
                match RenderTargets::new(&rs.device, size_px[0], size_px[1], format, samples) {
                    Ok(t) => t,
                    Err(e) => return self.fail(format!("3D view: {e}")),
                };
            match self.gpu.as_mut() {
                Some(gpu) => {
                    rs.renderer.write().update_egui_texture_from_wgpu_texture(
                        &rs.device,
                        targets.output_view(),
                        wgpu::FilterMode::Linear,
                        gpu.texture_id,
                    );
                    gpu.targets = targets;
                    gpu.shown = None;
                }
                None => {
                    let renderer = match Renderer::new(&rs.device, format, samples) {
                        Ok(r) => r,
                        Err(e) => return self.fail(format!("3D view: {e}")),
                    };
                    let texture_id = rs.renderer.write().register_native_texture(
                        &rs.device,
                        targets.output_view(),
                        wgpu::FilterMode::Linear,
                    );
                    self.gpu = Some(Gpu {
                        renderer,
                        targets,
                        texture_id,
                        shown: None,
                    });
                }
            }
        }
        let gpu = self.gpu.as_mut()?;
        if gpu
            .shown
            .as_ref()
            .is_some_and(|(s, c)| s == scene && *c == self.camera)
        {
            self.render_ms = [0.0; 3];
            return Some(gpu.texture_id);
        }
        let t0 = std::time::Instant::now();
        gpu.renderer
            .prepare(&rs.device, &rs.queue, scene, &self.camera, size_px);
        let t1 = std::time::Instant::now();
        let mut encoder = rs
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("quadplan viewport"),
            });
        let (color, resolve) = gpu.targets.color_attachment();
        gpu.renderer
            .render(&mut encoder, color, resolve, gpu.targets.depth_view());
        let commands = encoder.finish();
        let t2 = std::time::Instant::now();
        rs.queue.submit([commands]);
        let t3 = std::time::Instant::now();
        let ms = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64() * 1e3;
        self.render_ms = [ms(t0, t1), ms(t1, t2), ms(t2, t3)];
        gpu.shown = Some((scene.clone(), self.camera));
        Some(gpu.texture_id)
    }

    fn fail(&mut self, message: String) -> Option<egui::TextureId> {
        log::error!("{message}");
        self.error = Some(message);
        None
    }
}

/// The world axis held down (X, Y or Z key) to constrain a drag, if any.
fn held_axis(ui: &egui::Ui) -> Option<usize> {
    ui.input(|i| {
        [egui::Key::X, egui::Key::Y, egui::Key::Z]
            .iter()
            .position(|k| i.key_down(*k))
    })
}
