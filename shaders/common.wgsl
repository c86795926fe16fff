// Shared by every shader of the renderer (prepended at pipeline creation).

struct Globals {
    clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    light_direction: vec4<f32>,
    // width, height, 1/width, 1/height (pixels)
    viewport: vec4<f32>,
    // ambient, diffuse, rim, encode_srgb (1 when the target is not an sRGB format)
    lighting: vec4<f32>,
    // x: alpha below which line fragments are discarded
    line_params: vec4<f32>,
};

@group(0) @binding(0)
var<uniform> globals: Globals;

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let low = x * 12.92;
    let high = 1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, x <= vec3<f32>(0.0031308));
}

// Colours are computed in linear space; encode them when the target does not do it.
fn output_color(c: vec4<f32>) -> vec4<f32> {
    if globals.lighting.w > 0.5 {
        return vec4<f32>(linear_to_srgb(c.rgb), c.a);
    }
    return c;
}
