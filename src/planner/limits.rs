//! Every constraint of the planning problem (paper eqs. 10a-10d and 13), as normalised values
//! `g ≤ 0`, generic over the number type so the same code gives values (f64) and exact Jacobian
//! rows (dual numbers).

use super::ad::Scalar;
use super::model::Vehicle;
use super::obstacles::Collider;
use super::trajectory::FlatJets;
use serde::Serialize;

/// Which limit a constraint row expresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case", tag = "limit")]
pub enum LimitKind {
    /// Rotor i (1..=4) at its upper speed limit.
    RotorSpeedMax {
        /// Rotor number, 1-based as in the paper.
        rotor: u8,
    },
    /// Rotor i at its lower speed limit (eq. 13 with a margin).
    RotorSpeedMin {
        /// Rotor number, 1-based.
        rotor: u8,
    },
    /// Rotor i at its torque limit `|τ_i| ≤ τ_max` (eq. 10c).
    RotorTorque {
        /// Rotor number, 1-based.
        rotor: u8,
    },
    /// `|β| ≤ β_max`.
    Pitch,
    /// `|γ| ≤ γ_max`.
    Roll,
    /// `|α| ≤ α_max`.
    Yaw,
    /// Position inside the workspace box.
    Workspace,
    /// Clearance from obstacle i (0-based index in the scene).
    Clearance {
        /// Obstacle index.
        obstacle: usize,
    },
}

impl std::fmt::Display for LimitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LimitKind::RotorSpeedMax { rotor } => write!(f, "rotor {rotor} max speed"),
            LimitKind::RotorSpeedMin { rotor } => write!(f, "rotor {rotor} min speed"),
            LimitKind::RotorTorque { rotor } => write!(f, "rotor {rotor} torque"),
            LimitKind::Pitch => write!(f, "pitch"),
            LimitKind::Roll => write!(f, "roll"),
            LimitKind::Yaw => write!(f, "yaw"),
            LimitKind::Workspace => write!(f, "workspace"),
            LimitKind::Clearance { obstacle } => write!(f, "clearance from obstacle {obstacle}"),
        }
    }
}

/// Number of dynamic rows per sample: 4 upper rotor rows, 4 lower rotor rows, 2 pitch, 2 roll.
pub const DYNAMIC_ROWS: usize = 12;
/// The first of the dynamic rows that read only the attitude (pitch and roll, both ways).
pub const ATTITUDE_ROW: usize = 8;

/// The dynamic limit that a row index (0..DYNAMIC_ROWS) stands for.
pub fn dynamic_row_kind(vehicle: &Vehicle, row: usize) -> LimitKind {
    let torque_binds = vehicle.torque_max_nm / vehicle.drag_coeff
        < vehicle.rotor_speed_max_radps * vehicle.rotor_speed_max_radps;
    match row {
        0..=3 if torque_binds => LimitKind::RotorTorque {
            rotor: row as u8 + 1,
        },
        0..=3 => LimitKind::RotorSpeedMax {
            rotor: row as u8 + 1,
        },
        4..=7 => LimitKind::RotorSpeedMin {
            rotor: row as u8 - 3,
        },
        8 | 9 => LimitKind::Pitch,
        _ => LimitKind::Roll,
    }
}

/// The dynamic rows at one sample: normalised so that 0 is the limit and 1 is the limit's size.
#[inline(always)]
pub fn dynamic_rows<S: Scalar>(vehicle: &Vehicle, jets: &FlatJets<S>) -> [S; DYNAMIC_ROWS] {
    let state = vehicle.rotor_state(jets.accel_jets(), jets.yaw_jet());
    let w2_max = vehicle.rotor_speed_sq_max();
    let w2_min = vehicle.rotor_speed_min_radps * vehicle.rotor_speed_min_radps;
    let inv_w2 = 1.0 / w2_max;
    let w = state.rotor_speed_sq;
    let beta = state.pitch.v / vehicle.pitch_max_rad;
    let gamma = state.roll.v / vehicle.roll_max_rad;
    [
        w[0] * inv_w2 - 1.0,
        w[1] * inv_w2 - 1.0,
        w[2] * inv_w2 - 1.0,
        w[3] * inv_w2 - 1.0,
        (-w[0] + w2_min) * inv_w2,
        (-w[1] + w2_min) * inv_w2,
        (-w[2] + w2_min) * inv_w2,
        (-w[3] + w2_min) * inv_w2,
        beta - 1.0,
        -beta - 1.0,
        gamma - 1.0,
        -gamma - 1.0,
    ]
}

/// The attitude rows of [`dynamic_rows`] (rows [`ATTITUDE_ROW`] on), to the bit, from the
/// acceleration and yaw alone.
#[inline(always)]
pub fn attitude_rows<S: Scalar>(
    vehicle: &Vehicle,
    jets: &FlatJets<S>,
) -> [S; DYNAMIC_ROWS - ATTITUDE_ROW] {
    let accel = std::array::from_fn(|c| jets.position[c][2]);
    let (pitch, roll) = vehicle.attitude(accel, jets.yaw[0]);
    let beta = pitch / vehicle.pitch_max_rad;
    let gamma = roll / vehicle.roll_max_rad;
    [beta - 1.0, -beta - 1.0, gamma - 1.0, -gamma - 1.0]
}

/// Clearance row `(radius − signed_distance)/1 m` for the vehicle centre at `position`.
pub fn clearance_row<S: Scalar>(collider: &Collider, position: &[S; 3], radius_m: f64) -> S {
    let p = [
        position[0].value(),
        position[1].value(),
        position[2].value(),
    ];
    let c = collider.clearance(p);
    let g = c.gradient.map(|v| -v);
    S::chain(radius_m - c.distance_m, position, &g)
}
