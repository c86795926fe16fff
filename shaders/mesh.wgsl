// Instanced lit solids: ambient + one directional light + a rim term.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    // normal matrix columns; x.w = shading amount, y.w = rim factor
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) shading: vec2<f32>,
};

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let world_from_mesh = mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
    let normal_matrix = mat3x3<f32>(i.n0.xyz, i.n1.xyz, i.n2.xyz);
    let world = world_from_mesh * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = globals.clip_from_world * world;
    out.world = world.xyz;
    out.normal = normal_matrix * v.normal;
    out.color = i.color;
    out.shading = vec2<f32>(i.n0.w, i.n1.w);
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let to_eye = normalize(globals.eye.xyz - in.world);
    let light = globals.light_direction.xyz;
    let ambient = globals.lighting.x * (0.85 + 0.15 * n.z);
    let diffuse = globals.lighting.y * max(dot(n, light), 0.0);
    let facing = clamp(dot(n, to_eye), 0.0, 1.0);
    let rim = globals.lighting.z * in.shading.y * pow(1.0 - facing, 3.0);
    let lit = in.color.rgb * (ambient + diffuse) + vec3<f32>(rim);
    let rgb = mix(in.color.rgb, lit, in.shading.x);
    var alpha = in.color.a;
    if alpha < 1.0 {
        // Translucent solids: silhouettes a little more opaque so shapes stay readable.
        alpha = mix(alpha, 1.0, 0.5 * pow(1.0 - facing, 2.0));
    }
    return output_color(vec4<f32>(rgb, alpha));
}
