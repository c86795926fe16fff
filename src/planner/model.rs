//! The quadrotor model of the paper (section II): differential flatness (eq. 11b), inverse dynamics
//! (eq. 7), rotor mixing `Λ` (eq. 12) and rotor torques (eq. 6).
//!
//! Frames: world z is up and gravity acts along −z. Attitude is `world_from_body =
//! Rz(α) Ry(β) Rx(γ)` (eq. 2). Rotors sit on the body axes: 1 at +x, 2 at +y, 3 at −x, 4 at −y
//! (so that `u2 = l (T2 − T4)/Ixx` and `u3 = l (T3 − T1)/Iyy`, eq. 5b).

use super::ad::{Jet2, Scalar};
use serde::{Deserialize, Serialize};

/// Physical parameters of the vehicle and its limits. Defaults are the paper's Table I.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vehicle {
    /// Mass `m` in kg.
    pub mass_kg: f64,
    /// Arm length `l` (centre to rotor axis) in m.
    pub arm_length_m: f64,
    /// Body inertia about x in kg·m².
    pub ixx_kg_m2: f64,
    /// Body inertia about y in kg·m².
    pub iyy_kg_m2: f64,
    /// Body inertia about z in kg·m².
    pub izz_kg_m2: f64,
    /// Thrust coefficient `b`: `T_i = b θ̇_i²` (N·s²).
    pub thrust_coeff: f64,
    /// Drag coefficient `d`: `Q_i = d θ̇_i²` (N·m·s²).
    pub drag_coeff: f64,
    /// Gravity in m/s².
    pub gravity_mps2: f64,
    /// Upper rotor-speed limit in rad/s.
    pub rotor_speed_max_radps: f64,
    /// Lower rotor-speed limit in rad/s (strictly positive: eq. 11b is undefined at zero thrust).
    pub rotor_speed_min_radps: f64,
    /// Rotor torque limit `|τ_i| ≤ τ_max` in N·m.
    pub torque_max_nm: f64,
    /// Yaw limit `|α|` in rad.
    pub yaw_max_rad: f64,
    /// Pitch limit `|β|` in rad.
    pub pitch_max_rad: f64,
    /// Roll limit `|γ|` in rad.
    pub roll_max_rad: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        let ten_deg = 10f64.to_radians();
        Self {
            mass_kg: 0.5,
            arm_length_m: 0.2,
            ixx_kg_m2: 0.0622,
            iyy_kg_m2: 0.0733,
            izz_kg_m2: 0.0964,
            thrust_coeff: 4.74e-5,
            drag_coeff: 2.35e-7,
            gravity_mps2: 9.81,
            rotor_speed_max_radps: 180.0,
            rotor_speed_min_radps: 10.0,
            torque_max_nm: 0.05,
            yaw_max_rad: ten_deg,
            pitch_max_rad: ten_deg,
            roll_max_rad: ten_deg,
        }
    }
}

/// Why a vehicle cannot fly any trajectory at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A parameter is NaN, infinite, zero or negative where it must be positive.
    #[error("`{field}` must be a finite positive number, got {value}")]
    NotPositive {
        /// Field name as in the scene file.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Hover needs more rotor speed than the limit allows.
    #[error(
        "hover needs {} rad/s per rotor but rotor_speed_max_radps is {}",
        Readable(*.hover_radps),
        Readable(*.max_radps)
    )]
    CannotHover {
        /// Rotor speed needed to hover.
        hover_radps: f64,
        /// The configured limit.
        max_radps: f64,
    },
    /// Hover needs more torque than the limit allows.
    #[error("hover needs a rotor torque of {hover_nm:.3e} N·m but torque_max_nm is {max_nm:.3e}")]
    TorqueTooLow {
        /// Torque at hover.
        hover_nm: f64,
        /// The configured limit.
        max_nm: f64,
    },
    /// The lower rotor-speed limit is above hover (the vehicle could never hover).
    #[error(
        "rotor_speed_min_radps {} must lie below hover speed {} rad/s",
        Readable(*.min_radps),
        Readable(*.hover_radps)
    )]
    MinAboveHover {
        /// The configured lower limit.
        min_radps: f64,
        /// Hover speed.
        hover_radps: f64,
    },
}

/// A value for an error message: one decimal in the usual range, scientific notation where a
/// far-off parameter (a mass of 1e300 kg, say) would otherwise print hundreds of digits.
struct Readable(f64);

impl std::fmt::Display for Readable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_finite() && self.0.abs() >= 1e6 {
            write!(f, "{:.3e}", self.0)
        } else {
            write!(f, "{:.1}", self.0)
        }
    }
}

/// The rotor-level state at one instant, computed from the flat outputs.
#[derive(Debug, Clone, Copy)]
pub struct RotorState<S> {
    /// Pitch β in rad.
    pub pitch: Jet2<S>,
    /// Roll γ in rad.
    pub roll: Jet2<S>,
    /// Equivalent inputs `u1..u4` (eq. 7): u1 in m/s², u2..u4 in rad/s².
    pub u: [S; 4],
    /// Squared rotor speeds `θ̇_i²` in rad²/s² (eq. 12: `Λ⁻¹ u`).
    pub rotor_speed_sq: [S; 4],
}

impl Vehicle {
    /// Checks that the parameters describe a vehicle that can hover within its limits.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("arm_length_m", self.arm_length_m),
            ("ixx_kg_m2", self.ixx_kg_m2),
            ("iyy_kg_m2", self.iyy_kg_m2),
            ("izz_kg_m2", self.izz_kg_m2),
            ("thrust_coeff", self.thrust_coeff),
            ("drag_coeff", self.drag_coeff),
            ("gravity_mps2", self.gravity_mps2),
            ("rotor_speed_max_radps", self.rotor_speed_max_radps),
            ("rotor_speed_min_radps", self.rotor_speed_min_radps),
            ("torque_max_nm", self.torque_max_nm),
            ("yaw_max_rad", self.yaw_max_rad),
            ("pitch_max_rad", self.pitch_max_rad),
            ("roll_max_rad", self.roll_max_rad),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(VehicleError::NotPositive { field, value });
            }
        }
        let hover = self.hover_rotor_speed_radps();
        if hover >= self.rotor_speed_max_radps {
            return Err(VehicleError::CannotHover {
                hover_radps: hover,
                max_radps: self.rotor_speed_max_radps,
            });
        }
        let hover_torque = self.drag_coeff * hover * hover;
        if hover_torque >= self.torque_max_nm {
            return Err(VehicleError::TorqueTooLow {
                hover_nm: hover_torque,
                max_nm: self.torque_max_nm,
            });
        }
        if self.rotor_speed_min_radps >= hover {
            return Err(VehicleError::MinAboveHover {
                min_radps: self.rotor_speed_min_radps,
                hover_radps: hover,
            });
        }
        Ok(())
    }

    /// Rotor speed at hover: `sqrt(m g / (4 b))` (160.8 rad/s with Table I).
    pub fn hover_rotor_speed_radps(&self) -> f64 {
        (self.mass_kg * self.gravity_mps2 / (4.0 * self.thrust_coeff)).sqrt()
    }

    /// The largest squared rotor speed allowed by the speed and the torque limits together.
    pub fn rotor_speed_sq_max(&self) -> f64 {
        (self.rotor_speed_max_radps * self.rotor_speed_max_radps)
            .min(self.torque_max_nm / self.drag_coeff)
    }

    /// Inertia ratios `I1, I2, I3` of eq. (5).
    pub fn inertia_ratios(&self) -> [f64; 3] {
        let (ixx, iyy, izz) = (self.ixx_kg_m2, self.iyy_kg_m2, self.izz_kg_m2);
        [(iyy - izz) / ixx, (izz - ixx) / iyy, (ixx - iyy) / izz]
    }

    /// The mixing matrix `Λ` of eq. (12a): `u = Λ θ̇²`.
    pub fn mixing(&self) -> [[f64; 4]; 4] {
        let (b, d, l, m) = (
            self.thrust_coeff,
            self.drag_coeff,
            self.arm_length_m,
            self.mass_kg,
        );
        let (ixx, iyy, izz) = (self.ixx_kg_m2, self.iyy_kg_m2, self.izz_kg_m2);
        [
            [b / m, b / m, b / m, b / m],
            [0.0, l * b / ixx, 0.0, -l * b / ixx],
            [-l * b / iyy, 0.0, l * b / iyy, 0.0],
            [-d / izz, d / izz, -d / izz, d / izz],
        ]
    }

    /// `Λ⁻¹` in closed form: `θ̇² = Λ⁻¹ u`.
    pub fn mixing_inverse(&self) -> [[f64; 4]; 4] {
        let (b, d, l, m) = (
            self.thrust_coeff,
            self.drag_coeff,
            self.arm_length_m,
            self.mass_kg,
        );
        let (ixx, iyy, izz) = (self.ixx_kg_m2, self.iyy_kg_m2, self.izz_kg_m2);
        let t = m / (4.0 * b);
        let r = ixx / (2.0 * l * b);
        let p = iyy / (2.0 * l * b);
        let y = izz / (4.0 * d);
        [
            [t, 0.0, -p, -y],
            [t, r, 0.0, y],
            [t, 0.0, p, -y],
            [t, -r, 0.0, y],
        ]
    }

    /// Rotor torque of eq. (6): `τ_i = (−1)^(i+1) d θ̇_i²` (i = 1..4).
    pub fn rotor_torques(&self, rotor_speed_sq: [f64; 4]) -> [f64; 4] {
        let d = self.drag_coeff;
        [
            d * rotor_speed_sq[0],
            -d * rotor_speed_sq[1],
            d * rotor_speed_sq[2],
            -d * rotor_speed_sq[3],
        ]
    }

    /// Pitch and roll (eq. 11b) from the acceleration and yaw alone: the value parts of
    /// [`Self::rotor_state`]'s, by the same operations in the same order, so to the bit (a
    /// test checks it). The attitude limits need nothing else, and the Hessian of a sample
    /// whose only weighted rows are those limits costs a fraction of the rotor state's.
    #[inline(always)]
    pub fn attitude<S: Scalar>(&self, accel: [S; 3], yaw: S) -> (S, S) {
        let [ax, ay, az] = accel;
        let (ca, sa) = (yaw.cos(), yaw.sin());
        let lift = az + self.gravity_mps2;
        let u1 = (ax * ax + ay * ay + lift * lift).sqrt();
        let pitch = super::ad::atan2(ax * ca + ay * sa, lift);
        let roll = ((ax * sa - ay * ca) / u1).asin();
        (pitch, roll)
    }

    /// Pitch, roll, equivalent inputs and squared rotor speeds from the flat outputs.
    ///
    /// `accel_jets[c]` holds (acceleration, jerk, snap) of world axis c; `yaw` holds (α, α̇, α̈).
    #[inline(always)]
    pub fn rotor_state<S: Scalar>(&self, accel_jets: [Jet2<S>; 3], yaw: Jet2<S>) -> RotorState<S> {
        let [ax, ay, az] = accel_jets;
        let (ca, sa) = (yaw.cos(), yaw.sin());
        let lift = az + self.gravity_mps2;
        // eq. (7): u1 is the specific thrust.
        let u1 = (ax * ax + ay * ay + lift * lift).sqrt();
        // eq. (11b): β = atan((ẍ cα + ÿ sα)/(z̈ + g)), γ = asin((ẍ sα − ÿ cα)/u1).
        let pitch = Jet2::atan2(ax * ca + ay * sa, lift);
        let roll = ((ax * sa - ay * ca) / u1).asin();
        let [i1, i2, i3] = self.inertia_ratios();
        let u = [
            u1.v,
            roll.d2 - yaw.d1 * pitch.d1 * i1,
            pitch.d2 - yaw.d1 * roll.d1 * i2,
            yaw.d2 - roll.d1 * pitch.d1 * i3,
        ];
        let inv = self.mixing_inverse();
        let rotor_speed_sq = std::array::from_fn(|i| {
            u[0] * inv[i][0] + u[1] * inv[i][1] + u[2] * inv[i][2] + u[3] * inv[i][3]
        });
        RotorState {
            pitch,
            roll,
            u,
            rotor_speed_sq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(v: f64) -> Jet2<f64> {
        Jet2::new(v, 0.0, 0.0)
    }

    #[test]
    fn table_one_hover_speed() {
        let vehicle = Vehicle::default();
        assert!((vehicle.hover_rotor_speed_radps() - 160.84).abs() < 0.01);
        assert!(vehicle.validate().is_ok());
    }

    #[test]
    fn a_far_off_mass_reads_in_scientific_notation() {
        let heavy = Vehicle {
            mass_kg: 1e300,
            ..Vehicle::default()
        };
        let message = heavy.validate().map_err(|e| e.to_string());
        let Err(message) = message else {
            panic!("a 1e300 kg vehicle cannot hover");
        };
        assert!(message.len() < 120, "{message}");
        assert!(
            message.starts_with("hover needs 2.275e152 rad/s") && message.ends_with("is 180.0"),
            "{message}"
        );
        let slow = Vehicle {
            rotor_speed_max_radps: 150.0,
            ..Vehicle::default()
        };
        let message = slow.validate().map_err(|e| e.to_string());
        assert_eq!(
            message,
            Err("hover needs 160.8 rad/s per rotor but rotor_speed_max_radps is 150.0".into())
        );
    }

    #[test]
    fn impossible_vehicles_are_refused() {
        let slow = Vehicle {
            rotor_speed_max_radps: 150.0,
            ..Vehicle::default()
        };
        assert!(matches!(
            slow.validate(),
            Err(VehicleError::CannotHover { .. })
        ));
        let nan = Vehicle {
            mass_kg: f64::NAN,
            ..Vehicle::default()
        };
        assert!(matches!(
            nan.validate(),
            Err(VehicleError::NotPositive {
                field: "mass_kg",
                ..
            })
        ));
        let negative = Vehicle {
            ixx_kg_m2: -1.0,
            ..Vehicle::default()
        };
        assert!(negative.validate().is_err());
        let weak = Vehicle {
            torque_max_nm: 1e-3,
            ..Vehicle::default()
        };
        assert!(matches!(
            weak.validate(),
            Err(VehicleError::TorqueTooLow { .. })
        ));
    }

    #[test]
    fn mixing_inverse_is_the_inverse() {
        let vehicle = Vehicle::default();
        let a = vehicle.mixing();
        let b = vehicle.mixing_inverse();
        for (i, row) in a.iter().enumerate() {
            for j in 0..4 {
                let v: f64 = row.iter().zip(&b).map(|(aik, bk)| aik * bk[j]).sum();
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((v - expected).abs() < 1e-12, "({i},{j}) = {v}");
            }
        }
    }

    #[test]
    fn hover_state() {
        let vehicle = Vehicle::default();
        let s = vehicle.rotor_state([still(0.0), still(0.0), still(0.0)], still(0.3));
        let hover = vehicle.hover_rotor_speed_radps();
        for w2 in s.rotor_speed_sq {
            assert!((w2.sqrt() - hover).abs() < 1e-9);
        }
        assert!(s.pitch.v.abs() < 1e-15 && s.roll.v.abs() < 1e-15);
    }

    #[test]
    fn flatness_reproduces_forward_dynamics() {
        // Pick an attitude and thrust, produce the accelerations with eq. (5a), recover them.
        let vehicle = Vehicle::default();
        let (alpha, beta, gamma, u1) = (0.12_f64, -0.08_f64, 0.15_f64, 11.0_f64);
        let (ca, sa, cb, sb, cg, sg) = (
            alpha.cos(),
            alpha.sin(),
            beta.cos(),
            beta.sin(),
            gamma.cos(),
            gamma.sin(),
        );
        let ax = (ca * sb * cg + sa * sg) * u1;
        let ay = (sa * sb * cg - ca * sg) * u1;
        let az = -vehicle.gravity_mps2 + cb * cg * u1;
        let s = vehicle.rotor_state([still(ax), still(ay), still(az)], still(alpha));
        assert!((s.pitch.v - beta).abs() < 1e-12);
        assert!((s.roll.v - gamma).abs() < 1e-12);
        assert!((s.u[0] - u1).abs() < 1e-12);
        // Thrust from rotor speeds (eq. 12a) agrees with u1.
        let lambda = vehicle.mixing();
        let u1_back: f64 = (0..4).map(|i| lambda[0][i] * s.rotor_speed_sq[i]).sum();
        assert!((u1_back - u1).abs() < 1e-9);
    }

    #[test]
    fn rotor_torque_signs_follow_eq6() {
        let vehicle = Vehicle::default();
        let t = vehicle.rotor_torques([1e4; 4]);
        assert!(t[0] > 0.0 && t[1] < 0.0 && t[2] > 0.0 && t[3] < 0.0);
    }
}
