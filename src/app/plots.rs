//! The bottom panel's plots (egui_plot): one signal group of the trajectory against time with its
//! limits and a cursor at the playback time, and T per iterate. Hovering shows values.
//!
//! The curves are sampled once per trajectory (and plot kind) and kept until the trajectory
//! changes, so a frame only hands borrowed points to egui_plot.

use crate::planner::{Sample, Trajectory};
use eframe::egui;
use egui_plot::{HLine, HoverPosition, Legend, Line, Plot, PlotPoint, PlotPoints, VLine};

/// Samples per plotted curve.
const PLOT_SAMPLES: usize = 300;

/// Which plot the bottom panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlotKind {
    /// Rotor speeds w1..w4 with w_min and w_max.
    #[default]
    RotorSpeeds,
    /// Rotor torques with ±τ_max.
    Torques,
    /// Yaw α, pitch β and roll γ with their limits.
    Angles,
    /// Position x, y, z.
    Position,
    /// Velocity vx, vy, vz and the speed |v|.
    Velocity,
    /// The motion profile λ(t) and its rate λ'(t).
    Lambda,
}

impl PlotKind {
    /// Every kind, in the order of the selector.
    pub const ALL: [PlotKind; 6] = [
        PlotKind::RotorSpeeds,
        PlotKind::Torques,
        PlotKind::Angles,
        PlotKind::Position,
        PlotKind::Velocity,
        PlotKind::Lambda,
    ];

    /// The selector's label.
    pub fn label(self) -> &'static str {
        match self {
            PlotKind::RotorSpeeds => "rotor speeds",
            PlotKind::Torques => "torques",
            PlotKind::Angles => "angles",
            PlotKind::Position => "position",
            PlotKind::Velocity => "velocity",
            PlotKind::Lambda => "λ(t)",
        }
    }

    /// The unit of the y axis.
    pub fn unit(self) -> &'static str {
        match self {
            PlotKind::RotorSpeeds => "rad/s",
            PlotKind::Torques => "N·m",
            PlotKind::Angles => "°",
            PlotKind::Position => "m",
            PlotKind::Velocity => "m/s",
            PlotKind::Lambda => "λ, λ' (1/s)",
        }
    }

    /// The curves' names.
    fn names(self) -> &'static [&'static str] {
        match self {
            PlotKind::RotorSpeeds => &["w1", "w2", "w3", "w4"],
            PlotKind::Torques => &["τ1", "τ2", "τ3", "τ4"],
            PlotKind::Angles => &["α yaw", "β pitch", "γ roll"],
            PlotKind::Position => &["x", "y", "z"],
            PlotKind::Velocity => &["vx", "vy", "vz", "|v|"],
            PlotKind::Lambda => &["λ", "λ'"],
        }
    }

    /// Curve `c` of this kind at `s`.
    fn value(self, s: &Sample, c: usize) -> f64 {
        match self {
            PlotKind::RotorSpeeds => s.rotor_speed_radps()[c],
            PlotKind::Torques => s.torque_nm[c],
            PlotKind::Angles => s.attitude_rad[c].to_degrees(),
            PlotKind::Position => s.position_m[c],
            PlotKind::Velocity if c == 3 => s.speed_mps(),
            PlotKind::Velocity => s.velocity_mps[c],
            PlotKind::Lambda => s.lambda[c],
        }
    }
}

/// A horizontal limit line.
struct Limit {
    name: String,
    y: f64,
}

/// The sampled curves of one trajectory version and kind.
struct Curves {
    version: u64,
    kind: PlotKind,
    lines: Vec<(&'static str, Vec<PlotPoint>)>,
    limits: Vec<Limit>,
    convergence: Vec<PlotPoint>,
}

fn sample_curves(
    version: u64,
    kind: PlotKind,
    trajectory: Option<&Trajectory>,
    convergence: &[[f64; 2]],
) -> Curves {
    let convergence = convergence
        .iter()
        .map(|p| PlotPoint::new(p[0], p[1]))
        .collect();
    let Some(trajectory) = trajectory else {
        return Curves {
            version,
            kind,
            lines: Vec::new(),
            limits: Vec::new(),
            convergence,
        };
    };
    let total = trajectory.duration_s();
    let samples = trajectory.sample_every((total / PLOT_SAMPLES as f64).max(1e-3));
    let lines = kind
        .names()
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let points = samples
                .iter()
                .map(|s| PlotPoint::new(s.t_s, kind.value(s, c)))
                .collect();
            (*name, points)
        })
        .collect();
    let v = &trajectory.vehicle;
    let limit = |name: &str, y: f64| Limit {
        name: name.to_owned(),
        y,
    };
    let limits = match kind {
        PlotKind::RotorSpeeds => vec![
            limit("w_min", v.rotor_speed_min_radps),
            limit("w_max", v.rotor_speed_max_radps),
        ],
        PlotKind::Torques => vec![
            limit("-τ_max", -v.torque_max_nm),
            limit("τ_max", v.torque_max_nm),
        ],
        PlotKind::Angles => [
            ("α", v.yaw_max_rad),
            ("β", v.pitch_max_rad),
            ("γ", v.roll_max_rad),
        ]
        .iter()
        .filter(|(_, max)| max.is_finite())
        .flat_map(|(name, max)| {
            let deg = max.to_degrees();
            [
                limit(&format!("|{name}| max"), deg),
                limit(&format!("|{name}| max"), -deg),
            ]
        })
        .collect(),
        PlotKind::Position | PlotKind::Velocity | PlotKind::Lambda => Vec::new(),
    };
    Curves {
        version,
        kind,
        lines,
        limits,
        convergence,
    }
}

/// The bottom panel's state: the chosen kind and the sampled curves.
#[derive(Default)]
pub struct Plots {
    /// The signal group shown.
    pub kind: PlotKind,
    curves: Option<Curves>,
    signals_rect: Option<egui::Rect>,
}

impl Plots {
    /// Whether the curves of `version` and the current kind are cached (for tests of caching).
    pub fn is_cached(&self, version: u64) -> bool {
        self.curves
            .as_ref()
            .is_some_and(|c| c.version == version && c.kind == self.kind)
    }

    /// Where the signals plot was drawn last, in points (for tests that hover it).
    pub fn signals_rect(&self) -> Option<egui::Rect> {
        self.signals_rect
    }

    /// Shows the kind selector, the signals against time (with limits and a cursor at
    /// `playback_t_s`) and T per iterate. `version` names the trajectory: the curves are
    /// sampled again only when it or the kind changes.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        version: u64,
        trajectory: Option<&Trajectory>,
        convergence: &[[f64; 2]],
        playback_t_s: f64,
    ) {
        ui.horizontal(|ui| {
            for kind in PlotKind::ALL {
                ui.selectable_value(&mut self.kind, kind, kind.label());
            }
        });
        if !self.is_cached(version) {
            self.curves = Some(sample_curves(version, self.kind, trajectory, convergence));
        }
        let Some(curves) = &self.curves else {
            return;
        };
        let unit = self.kind.unit();
        let height = ui.available_height().max(60.0);
        let width = ui.available_width();
        ui.horizontal(|ui| {
            let signals = ui.allocate_ui(egui::vec2(width * 0.65, height), |ui| {
                Plot::new("quadplan signals")
                    .legend(Legend::default())
                    .height(height)
                    .x_axis_label("t (s)")
                    .y_axis_label(unit)
                    .label_formatter(|pos| hover_text(pos, "t", "s", unit))
                    .show(ui, |plot_ui| {
                        for (name, points) in &curves.lines {
                            plot_ui.line(Line::new(*name, PlotPoints::Borrowed(points)));
                        }
                        for limit in &curves.limits {
                            plot_ui.hline(
                                HLine::new(limit.name.as_str(), limit.y).color(egui::Color32::RED),
                            );
                        }
                        plot_ui.vline(VLine::new("now", playback_t_s).color(egui::Color32::GRAY));
                    })
                    .response
                    .rect
            });
            self.signals_rect = Some(signals.inner);
            ui.allocate_ui(egui::vec2(ui.available_width(), height), |ui| {
                Plot::new("quadplan convergence")
                    .height(height)
                    .x_axis_label("iterate")
                    .y_axis_label("T (s)")
                    .label_formatter(|pos| hover_text(pos, "iterate", "", "s"))
                    .show(ui, |plot_ui| {
                        plot_ui.line(Line::new("T", PlotPoints::Borrowed(&curves.convergence)));
                    });
            });
        });
    }
}

/// The hover label: the curve's name and the point's coordinates.
fn hover_text(pos: &HoverPosition<'_>, x_name: &str, x_unit: &str, y_unit: &str) -> Option<String> {
    let (name, p) = match pos {
        HoverPosition::NearDataPoint {
            plot_name,
            position,
            ..
        } => (*plot_name, position),
        HoverPosition::Elsewhere { position } => ("", position),
    };
    let x_unit = if x_unit.is_empty() {
        String::new()
    } else {
        format!(" {x_unit}")
    };
    let coordinates = format!("{x_name} = {:.3}{x_unit}\n{:.3} {y_unit}", p.x, p.y);
    Some(if name.is_empty() {
        coordinates
    } else {
        format!("{name}\n{coordinates}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_plot::PlotPoint;

    #[test]
    fn the_hover_text_names_the_curve_and_gives_units() {
        let near = HoverPosition::NearDataPoint {
            plot_name: "w2",
            position: PlotPoint::new(1.25, 171.5),
            index: 3,
        };
        assert_eq!(
            hover_text(&near, "t", "s", "rad/s").as_deref(),
            Some("w2\nt = 1.250 s\n171.500 rad/s")
        );
        let elsewhere = HoverPosition::Elsewhere {
            position: PlotPoint::new(4.0, -0.5),
        };
        assert_eq!(
            hover_text(&elsewhere, "iterate", "", "s").as_deref(),
            Some("iterate = 4.000\n-0.500 s")
        );
    }
}
