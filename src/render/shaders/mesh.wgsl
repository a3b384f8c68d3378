// Meshes of the 3D view (shell, pendulum, markers, shadow), one instance each.
// Colours are written gamma-encoded (as egui blends), lighting is done in linear space.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // Per instance: world_from_object = translate * rotate * scale.
    @location(2) translation: vec4<f32>,
    @location(3) rotation: vec4<f32>,
    @location(4) scale: vec4<f32>,
    @location(5) colour: vec4<f32>,
    // x: style (scene.rs `Style`, which picks the entry point); y: specular strength.
    @location(6) style: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) object: vec3<f32>,
    @location(3) colour: vec4<f32>,
    @location(4) style: vec4<f32>,
};

fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    var out: VertexOut;
    let world = in.translation.xyz + rotate(in.rotation, in.position * in.scale.xyz);
    out.clip = globals.clip_from_world * vec4<f32>(world, 1.0);
    out.world = world;
    // Normals transform with the inverse scale (non-uniform scale of the shaft).
    out.normal = rotate(in.rotation, in.normal / in.scale.xyz);
    out.object = in.position;
    out.colour = in.colour;
    out.style = in.style;
    return out;
}

fn to_linear(c: vec3<f32>) -> vec3<f32> {
    return pow(c, vec3<f32>(2.2));
}

fn to_gamma(c: vec3<f32>) -> vec3<f32> {
    return pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.2));
}

// Bands on the shell in its own frame: an equator and two meridians, darker octants in a
// checker, so that any rotation is plain to see.
fn shell_pattern(p: vec3<f32>) -> vec2<f32> {
    let band_half_width = 0.06;
    let band = min(min(abs(p.x), abs(p.y)), abs(p.z));
    let on_band = 1.0 - smoothstep(band_half_width - 0.015, band_half_width + 0.015, band);
    let octant = sign(p.x) * sign(p.y) * sign(p.z);
    return vec2<f32>(on_band, 0.5 + 0.5 * octant);
}

// Lighting of `base` (linear) at the fragment, written gamma-encoded with `alpha`.
fn shade(in: VertexOut, front: bool, base: vec3<f32>, alpha: f32) -> vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let l = normalize(globals.light.xyz);
    let v = normalize(globals.eye.xyz - in.world);
    let h = normalize(l + v);
    let diffuse = max(dot(n, l), 0.0);
    let specular = in.style.y * pow(max(dot(n, h), 0.0), 48.0);
    let ambient = globals.light.w;
    let lit = base * (ambient + (1.0 - ambient) * diffuse) + vec3<f32>(specular);
    return vec4<f32>(to_gamma(lit), alpha);
}

// One entry point per style (scene.rs `Style`), each its own pipeline.

@fragment
fn fs_lit(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade(in, front, to_linear(in.colour.rgb), in.colour.a);
}

@fragment
fn fs_shell(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let pattern = shell_pattern(in.object);
    let band_colour = to_linear(vec3<f32>(0.98, 0.78, 0.22));
    let base = mix(to_linear(in.colour.rgb) * (0.75 + 0.25 * pattern.y), band_colour, pattern.x);
    // Bands nearly opaque on the shell, as faint as the rest on a ghost.
    let alpha = in.colour.a;
    return shade(in, front, base, mix(alpha * (0.8 + 0.2 * pattern.y), min(0.92, 3.0 * alpha), pattern.x));
}

// Soft shadow: dark in the middle, fading to nothing at the rim.
@fragment
fn fs_shadow(in: VertexOut) -> @location(0) vec4<f32> {
    let r = length(in.object.xy);
    return vec4<f32>(0.0, 0.0, 0.0, in.colour.a * (1.0 - smoothstep(0.2, 1.0, r)));
}

@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    return in.colour;
}
