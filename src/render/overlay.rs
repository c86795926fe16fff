//! The 2D overlay: the colour-bar legend of the path value, drawn in pixels.

use glam::{Vec2, Vec4};

use super::color::{path_color, srgb};
use super::font::{push_text, text_width};
use super::gpu_types::OverlayVertex;
use super::scene::PathLegend;

/// Number of gradient slices of the colour bar.
const SLICES: usize = 32;

/// Where the colour bar sits: its rectangle in pixels (top-left origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegendLayout {
    /// Top-left corner of the bar (pixels).
    pub min: Vec2,
    /// Bottom-right corner of the bar (pixels).
    pub max: Vec2,
}

impl LegendLayout {
    /// The bar's rectangle for a viewport: at the right edge, vertically centred, value 1 at the top.
    #[must_use]
    pub fn for_viewport(viewport: Vec2) -> Self {
        let margin = (viewport.min_element() * 0.04).max(6.0);
        let width = (viewport.x * 0.018).clamp(8.0, 24.0);
        let height = viewport.y * 0.4;
        let max = Vec2::new(viewport.x - margin, (viewport.y + height) * 0.5);
        Self {
            min: Vec2::new(max.x - width, max.y - height),
            max,
        }
    }

    /// The pixel where the bar shows `value` (in `[0, 1]`), on its vertical centre line.
    #[must_use]
    pub fn pixel_for_value(&self, value: f32) -> Vec2 {
        let t = value.clamp(0.0, 1.0);
        Vec2::new(
            (self.min.x + self.max.x) * 0.5,
            self.max.y + (self.min.y - self.max.y) * t,
        )
    }
}

fn rect(out: &mut Vec<OverlayVertex>, min: Vec2, max: Vec2, top: Vec4, bottom: Vec4) {
    let v = |x: f32, y: f32, c: Vec4| OverlayVertex {
        position_px: [x, y],
        color: c.to_array(),
    };
    out.extend([
        v(min.x, min.y, top),
        v(min.x, max.y, bottom),
        v(max.x, max.y, bottom),
        v(min.x, min.y, top),
        v(max.x, max.y, bottom),
        v(max.x, min.y, top),
    ]);
}

/// Triangles (pixel coordinates) of the legend for `legend`; empty for [`PathLegend::None`].
#[must_use]
pub fn legend_vertices(legend: PathLegend, viewport: Vec2) -> Vec<OverlayVertex> {
    if matches!(legend, PathLegend::None) || viewport.min_element() < 48.0 {
        return Vec::new();
    }
    let layout = LegendLayout::for_viewport(viewport);
    let mut out = Vec::with_capacity(6 * (SLICES + 8));
    let frame = srgb(60, 66, 78, 1.0);
    let border = 1.0;
    // Frame behind the bar.
    rect(
        &mut out,
        layout.min - Vec2::splat(border),
        layout.max + Vec2::splat(border),
        frame,
        frame,
    );
    let height = layout.max.y - layout.min.y;
    for i in 0..SLICES {
        let v0 = i as f32 / SLICES as f32;
        let v1 = (i + 1) as f32 / SLICES as f32;
        let y_bottom = layout.max.y - height * v0;
        let y_top = layout.max.y - height * v1;
        rect(
            &mut out,
            Vec2::new(layout.min.x, y_top),
            Vec2::new(layout.max.x, y_bottom),
            path_color(v1),
            path_color(v0),
        );
    }
    // Ticks at 0, 0.5 and 1 (and at the limit 1.0 for rotor load: the same place).
    let tick = (layout.max.x - layout.min.x) * 0.6;
    for value in [0.0_f32, 0.25, 0.5, 0.75, 1.0] {
        let y = layout.max.y - height * value;
        let long = if value == 0.5 || value == 0.0 || value == 1.0 {
            tick
        } else {
            tick * 0.5
        };
        rect(
            &mut out,
            Vec2::new(layout.min.x - long, y - 0.75),
            Vec2::new(layout.min.x, y + 0.75),
            frame,
            frame,
        );
    }
    // Labels: the title above the bar, values at the bottom, middle and top ticks.
    let scale = (viewport.y / 360.0).round().max(1.0);
    let (title, top) = match legend {
        PathLegend::Speed { max_mps } => ("speed m/s".to_owned(), max_mps),
        PathLegend::RotorLoad => ("rotor load".to_owned(), 1.0),
        PathLegend::None => (String::new(), 1.0),
    };
    let title_width = text_width(&title, scale);
    push_text(
        &mut out,
        &title,
        Vec2::new(
            (layout.max.x - title_width).min(viewport.x - title_width - 2.0),
            layout.min.y - 6.0 - 9.0 * scale,
        ),
        scale,
        frame,
    );
    for value in [0.0_f32, 0.5, 1.0] {
        let label = format_value(top * value, top);
        let y = layout.max.y - height * value;
        let x = layout.min.x - tick - 3.0 * scale - text_width(&label, scale);
        push_text(
            &mut out,
            &label,
            Vec2::new(x, y - 3.5 * scale),
            scale,
            frame,
        );
    }
    out
}

/// A tick label: one decimal below 10, none above (a non-finite maximum prints as `-`).
fn format_value(value: f32, max: f32) -> String {
    if !value.is_finite() {
        "-".to_owned()
    } else if max.abs() < 10.0 {
        format!("{value:.1}")
    } else {
        format!("{value:.0}")
    }
}
