//! Colours: sRGB ↔ linear conversion and the colour maps (path value, rotor load).

use glam::Vec4;

/// A colour given as 8-bit sRGB components plus linear alpha, converted to linear RGBA for the GPU.
#[must_use]
pub fn srgb(r: u8, g: u8, b: u8, alpha: f32) -> Vec4 {
    Vec4::new(
        srgb_to_linear(f32::from(r) / 255.0),
        srgb_to_linear(f32::from(g) / 255.0),
        srgb_to_linear(f32::from(b) / 255.0),
        alpha,
    )
}

/// One sRGB-encoded channel in `[0, 1]` to linear.
#[must_use]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// One linear channel in `[0, 1]` to sRGB-encoded.
#[must_use]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear RGBA colour as the 8-bit sRGB RGBA an sRGB render target stores.
#[must_use]
pub fn linear_to_srgb8(color: Vec4) -> [u8; 4] {
    let to8 = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
    [
        to8(linear_to_srgb(color.x)),
        to8(linear_to_srgb(color.y)),
        to8(linear_to_srgb(color.z)),
        to8(color.w),
    ]
}

/// Control points of the path colour map (a "plasma"-like ramp, sRGB): dark violet → magenta → orange → yellow.
const PATH_MAP: [[u8; 3]; 6] = [
    [13, 8, 135],
    [106, 0, 168],
    [177, 42, 144],
    [225, 100, 98],
    [252, 166, 54],
    [240, 230, 33],
];

/// Control points of the rotor-load map (sRGB): green → yellow → red.
const ROTOR_MAP: [[u8; 3]; 3] = [[40, 180, 60], [245, 205, 30], [220, 30, 30]];

fn ramp(points: &[[u8; 3]], value: f32) -> Vec4 {
    let value = if value.is_finite() {
        value.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let last = points.len().saturating_sub(1);
    let x = value * last as f32;
    let i = (x.floor() as usize).min(last.saturating_sub(1));
    let t = x - i as f32;
    let (a, b) = match (points.get(i), points.get(i + 1)) {
        (Some(a), Some(b)) => (*a, *b),
        (Some(a), None) => (*a, *a),
        _ => return Vec4::ONE,
    };
    let mix = |k: usize| {
        let ca = f32::from(a[k]) / 255.0;
        let cb = f32::from(b[k]) / 255.0;
        srgb_to_linear(ca + (cb - ca) * t)
    };
    Vec4::new(mix(0), mix(1), mix(2), 1.0)
}

/// The path colour for a value in `[0, 1]` (clamped; NaN maps to 0), linear RGBA.
#[must_use]
pub fn path_color(value: f32) -> Vec4 {
    ramp(&PATH_MAP, value)
}

/// The rotor colour for speed / limit (0 green, 0.5 yellow, ≥ 1 red), linear RGBA.
#[must_use]
pub fn rotor_color(fraction: f32) -> Vec4 {
    ramp(&ROTOR_MAP, fraction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255u8 {
            let c = srgb(i, i, i, 1.0);
            assert_eq!(linear_to_srgb8(c)[0], i);
        }
    }

    #[test]
    fn maps_hit_their_end_points_and_clamp() {
        assert_eq!(linear_to_srgb8(path_color(0.0)), [13, 8, 135, 255]);
        assert_eq!(linear_to_srgb8(path_color(1.0)), [240, 230, 33, 255]);
        assert_eq!(path_color(2.0), path_color(1.0));
        assert_eq!(path_color(f32::NAN), path_color(0.0));
        assert_eq!(linear_to_srgb8(rotor_color(0.0)), [40, 180, 60, 255]);
        assert_eq!(linear_to_srgb8(rotor_color(1.0)), [220, 30, 30, 255]);
        assert_eq!(linear_to_srgb8(rotor_color(0.5)), [245, 205, 30, 255]);
    }
}
