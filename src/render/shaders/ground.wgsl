// The ground plane z = 0 with a metric grid: 0.1 m and 1 m lines, the X and Y axes, all
// fading into the background with distance from the view's centre.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> VertexOut {
    // The unit quad, stretched over the fade radius around the grid centre.
    let extent = globals.grid.z * 1.5;
    let world = globals.grid.xy + position.xy * extent;
    var out: VertexOut;
    out.clip = globals.clip_from_world * vec4<f32>(world, 0.0, 1.0);
    out.world = world;
    return out;
}

// Coverage of lines every `spacing` metres, `width_px` wide on screen (anti-aliased).
fn grid_lines(p: vec2<f32>, spacing: f32, width_px: f32) -> f32 {
    let q = p / spacing;
    let d = abs(fract(q - 0.5) - 0.5) / max(fwidth(q), vec2<f32>(1e-6));
    let line = min(d.x, d.y);
    return 1.0 - clamp(line - 0.5 * width_px + 0.5, 0.0, 1.0);
}

fn axis_line(d: f32, width_px: f32) -> f32 {
    let px = abs(d) / max(fwidth(d), 1e-6);
    return 1.0 - clamp(px - 0.5 * width_px + 0.5, 0.0, 1.0);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let dark = globals.grid.w > 0.5;
    let ground = select(vec3<f32>(0.86, 0.87, 0.85), vec3<f32>(0.17, 0.18, 0.20), dark);
    let minor_colour = select(vec3<f32>(0.70, 0.71, 0.69), vec3<f32>(0.26, 0.27, 0.30), dark);
    let major_colour = select(vec3<f32>(0.45, 0.46, 0.45), vec3<f32>(0.45, 0.47, 0.52), dark);
    // Minor lines fade out when they get closer than a few pixels apart.
    let minor_density = max(fwidth(in.world.x), fwidth(in.world.y)) / 0.1;
    let minor = grid_lines(in.world, 0.1, 1.0) * (1.0 - smoothstep(0.15, 0.4, minor_density));
    let major = grid_lines(in.world, 1.0, 1.6);
    var colour = mix(ground, minor_colour, minor);
    colour = mix(colour, major_colour, major);
    // The X axis (y = 0) red, the Y axis (x = 0) green, as the labels.
    colour = mix(colour, vec3<f32>(0.85, 0.25, 0.22), axis_line(in.world.y, 2.5));
    colour = mix(colour, vec3<f32>(0.20, 0.65, 0.30), axis_line(in.world.x, 2.5));
    let fade = smoothstep(0.55 * globals.grid.z, globals.grid.z, distance(in.world, globals.grid.xy));
    return vec4<f32>(mix(colour, globals.background.rgb, fade), 1.0);
}
