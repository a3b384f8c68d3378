// Copies the 3D view's own colour target into egui's frame (one triangle over the viewport).

@group(0) @binding(0) var scene: texture_2d<f32>;
@group(0) @binding(1) var scene_sampler: sampler;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: VertexOut;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

// egui prefers a gamma (non-sRGB) framebuffer; the scene is stored gamma-encoded.
@fragment
fn fs_gamma(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(scene, scene_sampler, in.uv).rgb, 1.0);
}

// For an sRGB framebuffer the hardware re-encodes: hand it linear values.
@fragment
fn fs_linear(in: VertexOut) -> @location(0) vec4<f32> {
    let c = textureSample(scene, scene_sampler, in.uv).rgb;
    return vec4<f32>(pow(c, vec3<f32>(2.2)), 1.0);
}
