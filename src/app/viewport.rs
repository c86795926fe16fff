//! The 3D viewport: the renderer draws into the app's own texture (MSAA + depth), egui shows it
//! as an image, and mouse input orbits, pans, zooms or drags control points.
//!
//! Rendering into an own texture works both in a window and in `egui_kittest`, whose egui pass
//! has no depth attachment. GPU failures are shown in the viewport and logged once; they never
//! panic.

use crate::render::{
    ray_plane_intersection, ray_sphere_hit, Camera, DrawScene, RenderTargets, Renderer,
};
use eframe::egui;
use eframe::egui_wgpu::{self, wgpu};
use glam::{Vec2, Vec3};

/// MSAA samples of the 3D view.
const SAMPLES: u32 = 4;

/// Pick radius of a control handle (m).
const HANDLE_PICK_RADIUS_M: f32 = 0.35;

/// Orbit speed (rad per point dragged).
const ORBIT_RAD_PER_POINT: f32 = 0.008;

/// What the user did to the scene in the viewport this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewportAction {
    /// Control point `index` (of the first segment's path, start = 0) was dragged to `position`.
    MovePoint {
        /// Index in [`DrawScene::control_points`].
        index: usize,
        /// New position (world, m).
        position: [f64; 3],
    },
}

struct Gpu {
    renderer: Renderer,
    targets: RenderTargets,
    texture_id: egui::TextureId,
}

struct PointDrag {
    index: usize,
    /// Point on the drag plane where the handle was.
    anchor: Vec3,
    /// Normal of the drag plane (the camera's forward when the drag began).
    normal: Vec3,
}

/// The 3D view and its camera.
pub struct Viewport {
    gpu: Option<Gpu>,
    error: Option<String>,
    /// The orbit camera.
    pub camera: Camera,
    framed: bool,
    drag: Option<PointDrag>,
    /// The handle under the pointer, if any.
    pub hovered_point: Option<usize>,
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
            hovered_point: None,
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

    /// Draws `scene` into the available space and handles mouse input.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        render_state: Option<&egui_wgpu::RenderState>,
        scene: &DrawScene,
    ) -> Option<ViewportAction> {
        let size_points = ui.available_size().max(egui::vec2(16.0, 16.0));
        let ppp = ui.ctx().pixels_per_point();
        let size_px = [
            ((size_points.x * ppp).round() as u32).max(1),
            ((size_points.y * ppp).round() as u32).max(1),
        ];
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
        self.input(ui, &response, scene, viewport)
    }

    fn input(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        scene: &DrawScene,
        viewport: Vec2,
    ) -> Option<ViewportAction> {
        let rect = response.rect;
        let pointer = response
            .hover_pos()
            .or_else(|| response.interact_pointer_pos())
            .map(|p| Vec2::new(p.x - rect.min.x, p.y - rect.min.y));
        self.hovered_point = pointer.and_then(|p| pick(&self.camera, scene, p, viewport));

        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom((-scroll * 0.002).exp());
            }
        }
        if response.drag_started_by(egui::PointerButton::Primary) {
            let press = ui
                .input(|i| i.pointer.press_origin())
                .map(|p| Vec2::new(p.x - rect.min.x, p.y - rect.min.y));
            self.drag = press
                .and_then(|p| pick(&self.camera, scene, p, viewport))
                .and_then(|index| {
                    let handle = scene.control_points.get(index)?;
                    Some(PointDrag {
                        index,
                        anchor: handle.position,
                        normal: self.camera.forward(),
                    })
                });
        }
        let mut action = None;
        if response.dragged_by(egui::PointerButton::Primary) {
            match (&self.drag, pointer) {
                (Some(drag), Some(p)) => {
                    let ray = self.camera.world_from_pixel_ray(p, viewport);
                    if let Some((_, hit)) = ray_plane_intersection(&ray, drag.anchor, drag.normal) {
                        action = Some(ViewportAction::MovePoint {
                            index: drag.index,
                            position: [f64::from(hit.x), f64::from(hit.y), f64::from(hit.z)],
                        });
                    }
                }
                _ => {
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
        let needs_targets = self
            .gpu
            .as_ref()
            .is_none_or(|g| g.targets.size() != size_px);
        if needs_targets {
            let targets =
                match RenderTargets::new(&rs.device, size_px[0], size_px[1], format, SAMPLES) {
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
                }
                None => {
                    let renderer = match Renderer::new(&rs.device, format, SAMPLES) {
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
                    });
                }
            }
        }
        let gpu = self.gpu.as_mut()?;
        gpu.renderer
            .prepare(&rs.device, &rs.queue, scene, &self.camera, size_px);
        let mut encoder = rs
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("quadplan viewport"),
            });
        let (color, resolve) = gpu.targets.color_attachment();
        gpu.renderer
            .render(&mut encoder, color, resolve, gpu.targets.depth_view());
        rs.queue.submit([encoder.finish()]);
        Some(gpu.texture_id)
    }

    fn fail(&mut self, message: String) -> Option<egui::TextureId> {
        log::error!("{message}");
        self.error = Some(message);
        None
    }
}

/// The nearest control handle under `pixel` (viewport points, top-left origin).
fn pick(camera: &Camera, scene: &DrawScene, pixel: Vec2, viewport: Vec2) -> Option<usize> {
    let ray = camera.world_from_pixel_ray(pixel, viewport);
    let last = scene.control_points.len().saturating_sub(1);
    scene
        .control_points
        .iter()
        .enumerate()
        // Start and goal are edited in the side panel, not dragged.
        .filter(|(i, _)| *i != 0 && *i != last)
        .filter_map(|(i, h)| ray_sphere_hit(&ray, h.position, HANDLE_PICK_RADIUS_M).map(|t| (i, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}
