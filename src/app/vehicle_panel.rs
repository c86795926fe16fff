//! The side panel's vehicle and limits: the paper's Table I parameters, the rotor-speed, torque
//! and attitude limits, the clearance radius and the workspace, as numbers.
//!
//! A parameter the scene file leaves out shows its default and enters the draft's `[vehicle]`
//! table only once edited, so that saving an untouched scene writes no defaults into it. The
//! scene check (`Scene::from_doc`) judges every value: an impossible vehicle (one that cannot
//! hover, say) shows its error and leaves the last valid scene planned.

use super::document::spanned;
use super::scene_panel::{named, vec3_ui};
use crate::planner::Vehicle;
use crate::scene::schema::{SceneDoc, VehicleDoc};
use crate::scene::DEFAULT_VEHICLE_RADIUS_M;
use eframe::egui;

/// A [`Vehicle`] field as the panel shows it.
struct Field {
    /// The field's name in [`Vehicle`] and in the scene's `[vehicle]` table.
    key: &'static str,
    /// What the panel calls it (also the widget's accessible name).
    label: &'static str,
    /// The unit shown: angles in degrees, everything else in SI.
    unit: &'static str,
}

impl Field {
    /// An angle field (`*_rad`), shown in degrees.
    fn is_angle(&self) -> bool {
        self.key.ends_with("_rad")
    }
}

const fn field(key: &'static str, label: &'static str, unit: &'static str) -> Field {
    Field { key, label, unit }
}

const PARAMETERS: [Field; 8] = [
    field("mass_kg", "mass", "kg"),
    field("arm_length_m", "arm length", "m"),
    field("ixx_kg_m2", "Ixx", "kg·m²"),
    field("iyy_kg_m2", "Iyy", "kg·m²"),
    field("izz_kg_m2", "Izz", "kg·m²"),
    field("thrust_coeff", "thrust coeff b", "N·s²"),
    field("drag_coeff", "drag coeff d", "N·m·s²"),
    field("gravity_mps2", "gravity", "m/s²"),
];

const LIMITS: [Field; 6] = [
    field("rotor_speed_min_radps", "rotor speed min", "rad/s"),
    field("rotor_speed_max_radps", "rotor speed max", "rad/s"),
    field("torque_max_nm", "rotor torque max", "N·m"),
    field("yaw_max_rad", "yaw max", "°"),
    field("pitch_max_rad", "pitch max", "°"),
    field("roll_max_rad", "roll max", "°"),
];

/// The number a TOML value holds, if any.
fn number(value: &toml::Value) -> Option<f64> {
    match value {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// [`Vehicle::default`] as a TOML table, made once (the panel reads it every frame).
fn defaults() -> &'static toml::Table {
    static DEFAULTS: std::sync::OnceLock<toml::Table> = std::sync::OnceLock::new();
    DEFAULTS.get_or_init(|| match toml::Value::try_from(Vehicle::default()) {
        Ok(toml::Value::Table(table)) => table,
        _ => toml::Table::new(),
    })
}

/// Table I's value of the [`Vehicle`] field `key`.
fn default_value(key: &str) -> Option<f64> {
    defaults().get(key).and_then(number)
}

fn lookup(table: &VehicleDoc, key: &str) -> Option<f64> {
    table
        .iter()
        .find(|(k, _)| k.get_ref() == key)
        .and_then(|(_, v)| number(v.get_ref()))
}

/// The value of the [`Vehicle`] field `key` (SI, radians) that the draft sets, read from either
/// spelling of an angle, else Table I's. A value that is no number (the scene check refuses it)
/// reads as the default.
pub fn vehicle_value(doc: &SceneDoc, key: &str) -> f64 {
    let table = doc.vehicle.as_ref().map(|t| t.get_ref());
    let set = table.and_then(|t| {
        lookup(t, key).or_else(|| {
            let stem = key.strip_suffix("_rad")?;
            lookup(t, &format!("{stem}_deg")).map(f64::to_radians)
        })
    });
    set.or_else(|| default_value(key)).unwrap_or(f64::NAN)
}

/// Sets the [`Vehicle`] field `key` in the draft's `[vehicle]` table to `value_si` (SI,
/// radians). An angle is written in degrees (`*_deg`), as people write it; the other spelling
/// is removed so that the table never sets one parameter twice.
pub fn set_vehicle_value(doc: &mut SceneDoc, key: &str, value_si: f64) {
    let table = doc
        .vehicle
        .get_or_insert_with(|| spanned(VehicleDoc::new()))
        .get_mut();
    let degrees_key = key.strip_suffix("_rad").map(|stem| format!("{stem}_deg"));
    table.retain(|k, _| k.get_ref() != key && Some(k.get_ref()) != degrees_key.as_ref());
    let (written_key, written) = match degrees_key {
        Some(deg) => (deg, value_si.to_degrees()),
        None => (key.to_owned(), value_si),
    };
    table.insert(spanned(written_key), spanned(toml::Value::Float(written)));
}

/// A number field for a value of any magnitude: dragging changes it by 0.5 % of itself (or of
/// `typical`, when larger: a zero still moves) per point, small values show in scientific
/// notation, and typed text may use it too.
fn magnitude_ui(ui: &mut egui::Ui, name: &str, value: &mut f64, typical: f64) -> bool {
    let speed = value.abs().max(typical.abs()) * 5e-3;
    let response = ui.add(
        egui::DragValue::new(value)
            .speed(speed)
            .custom_formatter(|v, _| {
                if v != 0.0 && v.abs() < 1e-2 {
                    format!("{v:.3e}")
                } else {
                    format!("{}", (v * 1e4).round() / 1e4)
                }
            })
            .custom_parser(|s| s.trim().parse::<f64>().ok()),
    );
    named(response, name, *value).changed()
}

/// Shows the vehicle parameters, limits, clearance radius and workspace; returns true when the
/// draft changed.
pub fn vehicle_ui(ui: &mut egui::Ui, doc: &mut SceneDoc) -> bool {
    let mut changed = false;
    egui::CollapsingHeader::new("vehicle and limits")
        .default_open(false)
        .show(ui, |ui| {
            egui::Grid::new("quadplan vehicle")
                .num_columns(2)
                .show(ui, |ui| {
                    for (i, field) in PARAMETERS.iter().chain(&LIMITS).enumerate() {
                        if i == 0 || i == PARAMETERS.len() {
                            ui.strong(if i == 0 { "vehicle" } else { "limits" });
                            ui.end_row();
                        }
                        ui.label(format!("{} ({})", field.label, field.unit));
                        // Shown units per SI unit.
                        let scale = if field.is_angle() {
                            1f64.to_degrees()
                        } else {
                            1.0
                        };
                        let mut shown = vehicle_value(doc, field.key) * scale;
                        let typical = default_value(field.key).unwrap_or(1.0) * scale;
                        if magnitude_ui(ui, field.label, &mut shown, typical) {
                            set_vehicle_value(doc, field.key, shown / scale);
                            changed = true;
                        }
                        ui.end_row();
                    }
                    ui.label("clearance radius (m)");
                    let mut radius = doc
                        .vehicle_radius_m
                        .as_ref()
                        .map_or(DEFAULT_VEHICLE_RADIUS_M, |r| *r.get_ref());
                    if magnitude_ui(
                        ui,
                        "clearance radius",
                        &mut radius,
                        DEFAULT_VEHICLE_RADIUS_M,
                    ) {
                        doc.vehicle_radius_m = Some(spanned(radius));
                        changed = true;
                    }
                    ui.end_row();
                });
            let workspace = doc.workspace.get_mut();
            ui.horizontal(|ui| {
                ui.label("workspace min");
                changed |= vec3_ui(ui, "workspace min", workspace.min.get_mut());
            });
            ui.horizontal(|ui| {
                ui.label("workspace max");
                changed |= vec3_ui(ui, "workspace max", workspace.max.get_mut());
            });
        });
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(vehicle: &str) -> SceneDoc {
        let text = format!(
            "[workspace]\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\n\
             [start]\nposition = [0.5, 0.5, 0.5]\n[goal]\nposition = [0.6, 0.5, 0.5]\n{vehicle}"
        );
        toml::from_str(&text).expect("a scene document")
    }

    #[test]
    fn unset_parameters_read_as_table_i() {
        let d = doc("");
        let table_i = Vehicle::default();
        assert_eq!(vehicle_value(&d, "mass_kg"), table_i.mass_kg);
        assert_eq!(vehicle_value(&d, "pitch_max_rad"), table_i.pitch_max_rad);
        assert!(PARAMETERS
            .iter()
            .chain(&LIMITS)
            .all(|f| vehicle_value(&d, f.key).is_finite()));
    }

    #[test]
    fn both_spellings_of_an_angle_are_read_and_an_edit_keeps_one() {
        let mut d = doc("[vehicle]\nroll_max_deg = 20\nrotor_speed_max_radps = 200.0\n");
        assert!((vehicle_value(&d, "roll_max_rad") - 20f64.to_radians()).abs() < 1e-12);
        assert_eq!(vehicle_value(&d, "rotor_speed_max_radps"), 200.0);
        set_vehicle_value(&mut d, "roll_max_rad", 15f64.to_radians());
        set_vehicle_value(&mut d, "mass_kg", 0.6);
        let keys: Vec<String> = d
            .vehicle
            .as_ref()
            .map(|t| t.get_ref().keys().map(|k| k.get_ref().clone()).collect())
            .unwrap_or_default();
        assert_eq!(keys, ["mass_kg", "roll_max_deg", "rotor_speed_max_radps"]);
        assert!((vehicle_value(&d, "roll_max_rad") - 15f64.to_radians()).abs() < 1e-12);
        // The edited document is a valid scene with those values.
        let scene = crate::scene::Scene::from_doc(d, "test.toml").expect("valid");
        let vehicle = scene.problem().vehicle;
        assert_eq!(vehicle.mass_kg, 0.6);
        assert!((vehicle.roll_max_rad - 15f64.to_radians()).abs() < 1e-12);
        assert_eq!(vehicle.rotor_speed_max_radps, 200.0);
    }

    #[test]
    fn every_field_is_a_vehicle_parameter() {
        assert!(PARAMETERS
            .iter()
            .chain(&LIMITS)
            .all(|f| default_value(f.key).is_some()));
        assert_eq!(
            PARAMETERS.len() + LIMITS.len(),
            defaults().len(),
            "a field is missing"
        );
    }
}
