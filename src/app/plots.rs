//! The bottom panel's plots (egui_plot): rotor speeds against their limits, torques, and the
//! convergence of T over the iterates.

use crate::planner::Trajectory;
use eframe::egui;
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, VLine};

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
    /// Yaw, pitch and roll.
    Angles,
}

/// Plots rotor speeds (or torques / angles) against time and T per iteration side by side.
pub fn plots_ui(
    ui: &mut egui::Ui,
    kind: &mut PlotKind,
    trajectory: Option<&Trajectory>,
    convergence: &[[f64; 2]],
    playback_t_s: f64,
) {
    ui.horizontal(|ui| {
        ui.selectable_value(kind, PlotKind::RotorSpeeds, "rotor speeds");
        ui.selectable_value(kind, PlotKind::Torques, "torques");
        ui.selectable_value(kind, PlotKind::Angles, "angles");
    });
    let height = ui.available_height().max(60.0);
    let width = ui.available_width();
    ui.horizontal(|ui| {
        ui.allocate_ui(egui::vec2(width * 0.65, height), |ui| {
            Plot::new("quadplan signals")
                .legend(Legend::default())
                .height(height)
                .x_axis_label("t (s)")
                .show(ui, |plot_ui| {
                    let Some(trajectory) = trajectory else {
                        return;
                    };
                    let total = trajectory.duration_s();
                    let samples = trajectory.sample_every((total / PLOT_SAMPLES as f64).max(1e-3));
                    let vehicle = &trajectory.vehicle;
                    let (names, limits): (&[&str], Vec<f64>) = match kind {
                        PlotKind::RotorSpeeds => (
                            &["w1", "w2", "w3", "w4"],
                            vec![vehicle.rotor_speed_min_radps, vehicle.rotor_speed_max_radps],
                        ),
                        PlotKind::Torques => (
                            &["τ1", "τ2", "τ3", "τ4"],
                            vec![-vehicle.torque_max_nm, vehicle.torque_max_nm],
                        ),
                        PlotKind::Angles => (&["yaw", "pitch", "roll"], Vec::new()),
                    };
                    for (c, name) in names.iter().enumerate() {
                        let points: PlotPoints = samples
                            .iter()
                            .map(|s| {
                                let y = match kind {
                                    PlotKind::RotorSpeeds => s.rotor_speed_radps()[c],
                                    PlotKind::Torques => s.torque_nm[c],
                                    PlotKind::Angles => s.attitude_rad[c].to_degrees(),
                                };
                                [s.t_s, y]
                            })
                            .collect();
                        plot_ui.line(Line::new(*name, points));
                    }
                    for y in limits {
                        plot_ui.hline(HLine::new("limit", y).color(egui::Color32::RED));
                    }
                    plot_ui.vline(VLine::new("now", playback_t_s).color(egui::Color32::GRAY));
                });
        });
        ui.allocate_ui(egui::vec2(ui.available_width(), height), |ui| {
            Plot::new("quadplan convergence")
                .height(height)
                .x_axis_label("iterate")
                .y_axis_label("T (s)")
                .show(ui, |plot_ui| {
                    plot_ui.line(Line::new("T", PlotPoints::from(convergence.to_vec())));
                });
        });
    });
}
