// Screen-space thick line segments with round caps: each segment is a quad of 4 vertices
// (indexed); the fragment shader keeps the pixels within width/2 of the projected segment.

struct LineIn {
    @location(0) start: vec3<f32>,
    @location(1) width_px: f32,
    @location(2) end: vec3<f32>,
    @location(3) depth_bias: f32,
    // sRGB-encoded RGBA8
    @location(4) start_color: vec4<f32>,
    @location(5) end_color: vec4<f32>,
    // 0 start/-side, 1 end/-side, 2 end/+side, 3 start/+side
    @location(6) corner: u32,
};

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    // segment end points in framebuffer pixels (top-left origin)
    @location(0) @interpolate(flat) ends: vec4<f32>,
    @location(1) @interpolate(flat) start_color: vec4<f32>,
    @location(2) @interpolate(flat) end_color: vec4<f32>,
    @location(3) @interpolate(flat) half_width: f32,
};

fn to_pixels(clip: vec4<f32>) -> vec2<f32> {
    let ndc = clip.xy / clip.w;
    return vec2<f32>((ndc.x + 1.0) * 0.5 * globals.viewport.x, (1.0 - ndc.y) * 0.5 * globals.viewport.y);
}

@vertex
fn vs_main(line: LineIn) -> LineOut {
    var c0 = globals.clip_from_world * vec4<f32>(line.start, 1.0);
    var c1 = globals.clip_from_world * vec4<f32>(line.end, 1.0);
    var out: LineOut;
    out.start_color = vec4<f32>(srgb_to_linear(line.start_color.rgb), line.start_color.a);
    out.end_color = vec4<f32>(srgb_to_linear(line.end_color.rgb), line.end_color.a);
    out.half_width = 0.5 * line.width_px;
    out.ends = vec4<f32>(0.0);
    // Clip against the near plane (z >= 0 in wgpu clip space).
    if c0.z < 0.0 && c1.z < 0.0 {
        out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    if c0.z < 0.0 {
        c0 = mix(c0, c1, c0.z / (c0.z - c1.z));
    } else if c1.z < 0.0 {
        c1 = mix(c1, c0, c1.z / (c1.z - c0.z));
    }
    let s0 = to_pixels(c0);
    let s1 = to_pixels(c1);
    out.ends = vec4<f32>(s0, s1);
    var along = s1 - s0;
    let length_px = length(along);
    if length_px > 1e-4 {
        along = along / length_px;
    } else {
        along = vec2<f32>(1.0, 0.0);
    }
    let across = vec2<f32>(-along.y, along.x);
    let corner = line.corner % 4u;
    let e = select(0.0, 1.0, corner == 1u || corner == 2u);
    let side = select(-1.0, 1.0, corner >= 2u);
    let grow = out.half_width + 1.0;
    var c = c0;
    var s = s0 - along * grow;
    if e > 0.5 {
        c = c1;
        s = s1 + along * grow;
    }
    s = s + across * side * grow;
    let ndc = vec2<f32>(s.x / globals.viewport.x * 2.0 - 1.0, 1.0 - s.y / globals.viewport.y * 2.0);
    let z = max(c.z - line.depth_bias * 1e-4 * c.w, 0.0);
    out.clip = vec4<f32>(ndc * c.w, z, c.w);
    return out;
}

@fragment
fn fs_main(in: LineOut) -> @location(0) vec4<f32> {
    let p = in.clip.xy;
    let a = in.ends.xy;
    let b = in.ends.zw;
    let ab = b - a;
    let len2 = dot(ab, ab);
    var t = 0.0;
    if len2 > 1e-8 {
        t = clamp(dot(p - a, ab) / len2, 0.0, 1.0);
    }
    let distance = length(p - (a + ab * t));
    let coverage = clamp(in.half_width + 0.5 - distance, 0.0, 1.0);
    if coverage <= globals.line_params.x {
        discard;
    }
    let color = mix(in.start_color, in.end_color, t);
    return output_color(vec4<f32>(color.rgb, coverage));
}
