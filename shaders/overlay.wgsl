// 2D overlay triangles in pixel coordinates (legend).

struct OverlayIn {
    @location(0) position_px: vec2<f32>,
    @location(1) color: vec4<f32>,
};

struct OverlayOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(v: OverlayIn) -> OverlayOut {
    var out: OverlayOut;
    let ndc = vec2<f32>(
        v.position_px.x * globals.viewport.z * 2.0 - 1.0,
        1.0 - v.position_px.y * globals.viewport.w * 2.0,
    );
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: OverlayOut) -> @location(0) vec4<f32> {
    return output_color(in.color);
}
