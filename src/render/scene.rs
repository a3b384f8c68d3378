//! What one frame of the 3D view draws, computed on the CPU without a GPU: uniforms, mesh
//! instances and ground ribbons. [`super::gpu`] only uploads and draws it.

use bytemuck::{Pod, Zeroable};
use glam::{DQuat, Mat4, Quat, Vec2, Vec3};

use super::camera::OrbitCamera;
use super::geometry::bob_offset;

/// Most mesh instances per frame (the instance buffer's size).
pub const MAX_INSTANCES: usize = 64;
/// Most ribbon vertices per frame, dynamic (trail, error lines) and static (path) each.
pub const MAX_LINE_VERTICES: usize = 24_576;

/// Per-frame uniforms (shaders/globals.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Globals {
    pub clip_from_world: [[f32; 4]; 4],
    pub eye: [f32; 4],
    /// Direction towards the light (xyz), ambient share (w).
    pub light: [f32; 4],
    /// Clear colour, gamma-encoded.
    pub background: [f32; 4],
    /// Grid fade centre (xy, m), fade radius (z, m), dark theme (w, 0 or 1).
    pub grid: [f32; 4],
    /// The target's width and height (xy, pixels) and the least width of a ribbon on it
    /// (z, pixels); set by the renderer, which knows the target ([`super::gpu`]).
    pub pixels: [f32; 4],
}

/// How a mesh instance is shaded: each style is its own fragment entry point of
/// shaders/mesh.wgsl, and so its own pipeline (a branch per pixel would cost a software
/// rasteriser every style's work on every pixel).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Lit = 0,
    /// Lit with the shell's bands and checker in its own frame.
    Shell = 1,
    /// A soft dark disc.
    Shadow = 2,
    Unlit = 3,
}

impl Style {
    pub const ALL: [Self; 4] = [Self::Lit, Self::Shell, Self::Shadow, Self::Unlit];

    /// The style an instance was made with (its `style[0]`).
    fn of(instance: &Instance) -> Self {
        Self::ALL
            .into_iter()
            .find(|s| *s as u32 as f32 == instance.style[0])
            .unwrap_or(Self::Lit)
    }
}

/// One mesh instance: `world_from_object = translate · rotate · scale`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Instance {
    pub translation: [f32; 4],
    /// Unit quaternion (x, y, z, w).
    pub rotation: [f32; 4],
    pub scale: [f32; 4],
    /// Gamma-encoded RGBA.
    pub colour: [f32; 4],
    /// Style (x), specular strength (y).
    pub style: [f32; 4],
}

/// A vertex of a ground ribbon.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    pub position: [f32; 3],
    /// Gamma-encoded RGBA, 0–255.
    pub colour: [u8; 4],
    /// From the ribbon's centre line to this vertex, m (the line shader widens a ribbon
    /// that would be thinner than [`Globals::pixels`]' least width on screen).
    pub side: [f32; 2],
}

/// The unit meshes ([`super::mesh`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshKind {
    /// The shell.
    Sphere,
    /// A small sphere: a pendulum's bob, the axle, the desired position's marker (fewer facets
    /// when drawn lean).
    Ball,
    Cylinder,
    Cone,
    Disc,
}

impl MeshKind {
    pub const ALL: [Self; 5] = [
        Self::Sphere,
        Self::Ball,
        Self::Cylinder,
        Self::Cone,
        Self::Disc,
    ];
}

/// A draw call: one instance of one mesh. Translucent draws come after the opaque ones,
/// farther groups (a robot, the desired marker) first, each group in the order it was
/// pushed (a robot's shell last, around its pendulum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    pub mesh: MeshKind,
    pub instance: u32,
    pub style: Style,
    pub translucent: bool,
    /// Distance of the draw's group from the eye, m.
    pub group_distance: f32,
}

/// One robot as the view shows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotPose {
    /// Contact point on the ground `(X, Y)`, m.
    pub position_m: [f64; 2],
    /// Shell radius ρ, m.
    pub radius_m: f64,
    /// `world_from_shell`, from rolling without slipping.
    pub orientation: DQuat,
    /// Pendulum length h, m.
    pub pendulum_length_m: f64,
    /// True tilts `(δx, δy)`, rad.
    pub tilt_rad: [f64; 2],
    /// The observer's tilts `(δ̂x, δ̂y)`, rad, drawn as a ghost pendulum when given.
    pub tilt_estimate_rad: Option<[f64; 2]>,
    /// Applied torques as signed shares of the limit (−1…1), each signed by the
    /// acceleration it gives at rest (`J` at rest, eq. 45), so an arrow points the way the
    /// torque pushes the robot; drawn when given.
    pub torque_push: Option<[f64; 2]>,
    /// Shell tint (gamma RGB); other variants of a comparison get their own.
    pub tint: [f32; 3],
    /// A fainter robot (a compared variant).
    pub ghost: bool,
}

/// Everything the view needs from the app for one frame.
#[derive(Clone, Copy, Debug)]
pub struct SceneInput<'a> {
    pub camera: &'a OrbitCamera,
    /// Width / height of the view.
    pub aspect: f32,
    pub dark: bool,
    pub robots: &'a [RobotPose],
    /// Where the robot should be, `G_d(t)`, m.
    pub desired_m: Option<[f64; 2]>,
    /// The robot's past positions (m) with their age (s), oldest first.
    pub trail: &'a [([f64; 2], f32)],
    /// Age at which the trail has faded out, s.
    pub trail_secs: f32,
    /// The floor's inclination: the rotation from the floor's frame (in which everything
    /// above is given, the ground at `z = 0`) to the world's, where gravity points down.
    pub floor: Quat,
}

/// The rotation that tilts a floor by `slope_rad` so that it falls towards the direction
/// `downhill_heading_rad` (from +X towards +Y): about the floor's line `z × d`.
pub fn floor_rotation(slope_rad: f64, downhill_heading_rad: f64) -> Quat {
    let (sin, cos) = downhill_heading_rad.sin_cos();
    Quat::from_axis_angle(Vec3::new(-sin as f32, cos as f32, 0.0), slope_rad as f32)
}

/// The CPU side of one frame. Buffers are kept and refilled, so a steady frame allocates
/// nothing.
#[derive(Clone, Debug, Default)]
pub struct SceneFrame {
    pub globals: Globals,
    pub instances: Vec<Instance>,
    pub draws: Vec<Draw>,
    /// Trail and error line.
    pub lines: Vec<LineVertex>,
    /// The reference path, rebuilt only when `path_key` changes.
    pub path: Vec<LineVertex>,
    pub path_key: u64,
    /// The group being pushed, as [`Draw::group_distance`].
    group_distance: f32,
}

pub const BLUE: [f32; 3] = [0.27, 0.51, 0.90];
const PENDULUM: [f32; 3] = [0.94, 0.59, 0.16];
const ESTIMATE: [f32; 3] = [0.20, 0.80, 0.85];
const DESIRED: [f32; 3] = [0.86, 0.27, 0.27];
const TORQUE: [f32; 3] = [0.62, 0.36, 0.90];

/// Heights of the ribbons above the ground, m: drawn in this order without depth writes.
const PATH_Z: f32 = 0.0015;
const TRAIL_Z: f32 = 0.0025;
const ERROR_Z: f32 = 0.0035;

/// Clear colour of the view in each theme (gamma RGB).
pub fn background(dark: bool) -> [f32; 3] {
    if dark {
        [0.11, 0.12, 0.14]
    } else {
        [0.95, 0.95, 0.94]
    }
}

impl SceneFrame {
    /// Fills the frame for `input` (the path is left alone: see [`Self::set_path`]).
    pub fn build(&mut self, input: &SceneInput<'_>) {
        self.instances.clear();
        self.draws.clear();
        self.lines.clear();
        let camera = input.camera;
        // The scene is built in the floor's frame; the camera looks at the world.
        let world_to_floor = input.floor.inverse();
        let eye = world_to_floor * camera.eye();
        let target = world_to_floor * camera.target;
        let bg = background(input.dark);
        // Fade the grid a few view distances out, at least 4 m.
        let fade_radius = (camera.distance_m * 2.5).max(4.0);
        let clip_from_floor = camera.clip_from_world(input.aspect) * Mat4::from_quat(input.floor);
        self.globals = Globals {
            clip_from_world: clip_from_floor.to_cols_array_2d(),
            eye: eye.extend(1.0).to_array(),
            light: Vec3::new(0.45, -0.35, 0.82)
                .normalize()
                .extend(0.38)
                .to_array(),
            background: [bg[0], bg[1], bg[2], 1.0],
            grid: [
                target.x,
                target.y,
                fade_radius,
                f32::from(u8::from(input.dark)),
            ],
            pixels: [0.0; 4],
        };

        self.trail(input);
        if let (Some(desired), Some(robot)) = (input.desired_m, input.robots.first()) {
            let d = to_vec2(desired);
            let contact = to_vec2(robot.position_m);
            let colour = rgba8(DESIRED, 0.9);
            let segment = [(d, colour), (contact, colour)];
            ribbon(&mut self.lines, segment, 0.006, ERROR_Z, MAX_LINE_VERTICES);
            self.group_distance = d.extend(0.0).distance(eye);
            // The ghost marker: a ring on the ground and a small ball above it.
            self.push(
                MeshKind::Disc,
                instance(
                    d.extend(0.001),
                    Quat::IDENTITY,
                    Vec3::splat(0.035),
                    DESIRED,
                    0.5,
                    Style::Unlit,
                ),
                true,
            );
            self.push(
                MeshKind::Ball,
                instance(
                    d.extend(0.02),
                    Quat::IDENTITY,
                    Vec3::splat(0.02),
                    DESIRED,
                    1.0,
                    Style::Lit,
                ),
                false,
            );
        }
        for robot in input.robots {
            let centre = to_vec2(robot.position_m).extend(robot.radius_m as f32);
            self.group_distance = centre.distance(eye);
            self.robot(robot);
        }
        // Opaque first; translucent groups back to front, stable within a group.
        self.draws.sort_by(|a, b| {
            a.translucent
                .cmp(&b.translucent)
                .then(if a.translucent && b.translucent {
                    b.group_distance.total_cmp(&a.group_distance)
                } else {
                    std::cmp::Ordering::Equal
                })
        });
    }

    /// Rebuilds the path ribbon from `points` (m) if `key` differs from the last one.
    pub fn set_path(&mut self, key: u64, points: impl IntoIterator<Item = [f64; 2]>) {
        if key == self.path_key && !self.path.is_empty() {
            return;
        }
        self.path_key = key;
        self.path.clear();
        let colour = rgba8([0.35, 0.38, 0.42], 0.85);
        let points = points.into_iter().map(|p| (to_vec2(p), colour));
        ribbon(&mut self.path, points, 0.008, PATH_Z, MAX_LINE_VERTICES);
    }

    fn trail(&mut self, input: &SceneInput<'_>) {
        let fade = input.trail_secs.max(1e-3);
        let points = input.trail.iter().map(|&(p, age)| {
            let alpha = (1.0 - age / fade).clamp(0.0, 1.0);
            (to_vec2(p), rgba8(BLUE, 0.9 * alpha * alpha))
        });
        // Room is kept for the error line, drawn over the trail.
        ribbon(
            &mut self.lines,
            points,
            0.014,
            TRAIL_Z,
            MAX_LINE_VERTICES - 6,
        );
    }

    fn push(&mut self, mesh: MeshKind, instance: Instance, translucent: bool) {
        if self.instances.len() < MAX_INSTANCES {
            self.draws.push(Draw {
                mesh,
                instance: self.instances.len() as u32,
                style: Style::of(&instance),
                translucent,
                group_distance: self.group_distance,
            });
            self.instances.push(instance);
        }
    }

    fn robot(&mut self, robot: &RobotPose) {
        let rho = robot.radius_m as f32;
        let centre = to_vec2(robot.position_m).extend(rho);
        let ghost = if robot.ghost { 0.45 } else { 1.0 };
        self.push(
            MeshKind::Disc,
            instance(
                to_vec2(robot.position_m).extend(0.0005),
                Quat::IDENTITY,
                Vec3::new(1.15 * rho, 1.15 * rho, 1.0),
                [0.0; 3],
                0.45 * ghost,
                Style::Shadow,
            ),
            true,
        );
        let bob_radius = 0.16 * rho;
        self.pendulum(
            centre,
            robot,
            robot.tilt_rad,
            PENDULUM,
            ghost,
            robot.ghost,
            bob_radius,
        );
        if let Some(estimate) = robot.tilt_estimate_rad {
            self.pendulum(
                centre,
                robot,
                estimate,
                ESTIMATE,
                0.45 * ghost,
                true,
                0.8 * bob_radius,
            );
        }
        if let Some(push) = robot.torque_push {
            self.torque_arrows(centre, rho, push);
        }
        // The axle at the centre, then the shell around everything.
        self.push(
            MeshKind::Ball,
            instance(
                centre,
                Quat::IDENTITY,
                Vec3::splat(0.05 * rho),
                [0.5, 0.5, 0.55],
                ghost,
                Style::Lit,
            ),
            robot.ghost,
        );
        let orientation = robot.orientation.as_quat().normalize();
        self.push(
            MeshKind::Sphere,
            instance(
                centre,
                orientation,
                Vec3::splat(rho),
                robot.tint,
                0.30 * ghost,
                Style::Shell,
            )
            .with_specular(0.35),
            true,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn pendulum(
        &mut self,
        centre: Vec3,
        robot: &RobotPose,
        tilt_rad: [f64; 2],
        colour: [f32; 3],
        alpha: f32,
        translucent: bool,
        bob_radius: f32,
    ) {
        let offset = bob_offset(tilt_rad, robot.pendulum_length_m).as_vec3();
        if !offset.is_finite() {
            return;
        }
        let length = offset.length();
        let rotation = Quat::from_rotation_arc(Vec3::Z, offset.normalize_or(-Vec3::Z));
        let shaft = 0.025 * robot.radius_m as f32;
        self.push(
            MeshKind::Cylinder,
            instance(
                centre,
                rotation,
                Vec3::new(shaft, shaft, length),
                colour,
                alpha,
                Style::Lit,
            ),
            translucent,
        );
        self.push(
            MeshKind::Ball,
            instance(
                centre + offset,
                Quat::IDENTITY,
                Vec3::splat(bob_radius),
                colour,
                alpha,
                Style::Lit,
            )
            .with_specular(0.5),
            translucent,
        );
    }

    /// An arrow per axis (X, Y) out of the shell, as long as the torque's share of the limit.
    fn torque_arrows(&mut self, centre: Vec3, rho: f32, push: [f64; 2]) {
        for (axis, dir) in [Vec3::X, Vec3::Y].into_iter().enumerate() {
            let share = push[axis].clamp(-1.0, 1.0) as f32;
            if share.is_nan() || share.abs() <= 0.02 {
                continue;
            }
            let dir = dir * share.signum();
            let length = 1.6 * rho * share.abs();
            let start = centre + dir * 1.05 * rho;
            let rotation = Quat::from_rotation_arc(Vec3::Z, dir);
            let width = 0.04 * rho;
            self.push(
                MeshKind::Cylinder,
                instance(
                    start,
                    rotation,
                    Vec3::new(width, width, length),
                    TORQUE,
                    1.0,
                    Style::Lit,
                ),
                false,
            );
            self.push(
                MeshKind::Cone,
                instance(
                    start + dir * length,
                    rotation,
                    Vec3::new(2.5 * width, 2.5 * width, 0.25 * rho),
                    TORQUE,
                    1.0,
                    Style::Lit,
                ),
                false,
            );
        }
    }
}

impl Instance {
    fn with_specular(mut self, strength: f32) -> Self {
        self.style[1] = strength;
        self
    }
}

fn instance(
    translation: Vec3,
    rotation: Quat,
    scale: Vec3,
    rgb: [f32; 3],
    alpha: f32,
    style: Style,
) -> Instance {
    Instance {
        translation: translation.extend(1.0).to_array(),
        rotation: rotation.to_array(),
        scale: scale.extend(1.0).to_array(),
        colour: [rgb[0], rgb[1], rgb[2], alpha],
        style: [style as u32 as f32, 0.0, 0.0, 0.0],
    }
}

fn to_vec2(p: [f64; 2]) -> Vec2 {
    Vec2::new(p[0] as f32, p[1] as f32)
}

fn rgba8(rgb: [f32; 3], alpha: f32) -> [u8; 4] {
    let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    [c(rgb[0]), c(rgb[1]), c(rgb[2]), c(alpha)]
}

/// Appends a flat ribbon `width_m` wide at height `z_m` along `points` (two triangles per
/// segment), stopping before `out` holds more than `max_vertices`. Non-finite points break
/// the ribbon.
fn ribbon(
    out: &mut Vec<LineVertex>,
    points: impl IntoIterator<Item = (Vec2, [u8; 4])>,
    width_m: f32,
    z_m: f32,
    max_vertices: usize,
) {
    let half = 0.5 * width_m;
    let mut previous: Option<(Vec2, [u8; 4])> = None;
    for (p, colour) in points {
        if !p.is_finite() {
            previous = None;
            continue;
        }
        if let Some((q, q_colour)) = previous {
            let along = p - q;
            if along.length_squared() < 1e-12 {
                continue;
            }
            if out.len() + 6 > max_vertices {
                return;
            }
            let side = along.perp().normalize() * half;
            let v = |p: Vec2, side: Vec2, colour| LineVertex {
                position: [p.x + side.x, p.y + side.y, z_m],
                colour,
                side: side.to_array(),
            };
            let (a, b) = (v(q, -side, q_colour), v(q, side, q_colour));
            let (c, d) = (v(p, side, colour), v(p, -side, colour));
            out.extend([a, b, c, a, c, d]);
        }
        previous = Some((p, colour));
    }
}

/// `world_from_object` of an instance, as the vertex shader applies it (for tests).
pub fn world_from_object(instance: &Instance) -> Mat4 {
    let t = Vec3::from_slice(&instance.translation[..3]);
    let r = Quat::from_array(instance.rotation);
    let s = Vec3::from_slice(&instance.scale[..3]);
    Mat4::from_scale_rotation_translation(s, r, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each ribbon vertex knows its offset from the centre line, across the segment and half
    /// the width long, which the line shader widens when the ribbon is thin on screen.
    #[test]
    fn a_ribbon_vertex_knows_its_side() {
        let mut out = Vec::new();
        let colour = [255; 4];
        let points = [(Vec2::ZERO, colour), (Vec2::new(1.0, 0.0), colour)];
        ribbon(&mut out, points, 0.01, 0.002, 100);
        assert_eq!(out.len(), 6);
        for v in &out {
            let side = Vec2::from(v.side);
            let centre = Vec2::new(v.position[0], v.position[1]) - side;
            assert!(
                centre.y.abs() < 1e-7 && (centre.x.abs() < 1e-7 || (centre.x - 1.0).abs() < 1e-7)
            );
            assert!(
                (side.length() - 0.005).abs() < 1e-7 && side.x.abs() < 1e-7,
                "{side}"
            );
            assert_eq!(v.position[2], 0.002);
        }
    }

    fn pose(tilt: [f64; 2]) -> RobotPose {
        RobotPose {
            position_m: [0.5, -0.2],
            radius_m: 0.2,
            orientation: DQuat::from_rotation_x(0.3),
            pendulum_length_m: 0.075,
            tilt_rad: tilt,
            tilt_estimate_rad: Some([0.0, 0.0]),
            torque_push: Some([0.5, -1.0]),
            tint: BLUE,
            ghost: false,
        }
    }

    fn build(robots: &[RobotPose], trail: &[([f64; 2], f32)]) -> SceneFrame {
        let camera = OrbitCamera::default();
        let mut frame = SceneFrame::default();
        frame.build(&SceneInput {
            camera: &camera,
            aspect: 1.5,
            dark: true,
            robots,
            desired_m: Some([1.0, 0.0]),
            trail,
            trail_secs: 20.0,
            floor: Quat::IDENTITY,
        });
        frame
    }

    /// The bob drawn is where the model puts it: centre of the shell plus `bob_offset`.
    #[test]
    fn pendulum_bob_sits_at_the_models_position() {
        let tilt = [0.4, -0.25];
        let robot = pose(tilt);
        let frame = build(&[robot], &[]);
        let centre = Vec3::new(0.5, -0.2, 0.2);
        let expected = centre + bob_offset(tilt, 0.075).as_vec3();
        let bob = frame
            .instances
            .iter()
            .find(|i| Vec3::from_slice(&i.translation[..3]).distance(expected) < 1e-6);
        assert!(bob.is_some(), "no instance at the bob position {expected}");
        // The shaft's far end reaches the bob.
        let shaft = frame
            .draws
            .iter()
            .find(|d| d.mesh == MeshKind::Cylinder)
            .map(|d| frame.instances[d.instance as usize])
            .unwrap();
        let end = world_from_object(&shaft).transform_point3(Vec3::Z);
        assert!(
            end.distance(expected) < 1e-5,
            "shaft ends at {end}, bob at {expected}"
        );
    }

    #[test]
    fn shell_rests_on_the_ground_and_is_drawn_last() {
        let frame = build(&[pose([0.0, 0.0])], &[]);
        let last = frame.draws.last().unwrap();
        let shell = frame.instances[last.instance as usize];
        assert_eq!(shell.style[0], Style::Shell as u32 as f32);
        assert_eq!(shell.translation[2], 0.2);
        assert_eq!(shell.scale[..3], [0.2, 0.2, 0.2]);
        assert!(
            frame
                .draws
                .iter()
                .all(|d| (d.instance as usize) < frame.instances.len())
        );
        let first_translucent = frame.draws.iter().position(|d| d.translucent).unwrap();
        assert!(
            frame.draws[first_translucent..]
                .iter()
                .all(|d| d.translucent)
        );
    }

    /// Whatever the tilt, each robot's shell is drawn after everything inside it, and the
    /// farther robot before the nearer one.
    #[test]
    fn translucent_draws_go_back_to_front_by_robot_with_the_shell_last() {
        let camera = OrbitCamera::default();
        // The bob swings towards the eye (which looks from −Y).
        let mut near = pose([0.3, 1.2]);
        near.position_m = [0.0, -1.0];
        let mut far = pose([0.0, 0.0]);
        far.position_m = [0.0, 2.0];
        far.ghost = true;
        far.tilt_estimate_rad = Some([0.5, 0.5]);
        let frame = build(&[near, far], &[]);
        let translucent: Vec<&Draw> = frame.draws.iter().filter(|d| d.translucent).collect();
        let is_shell =
            |d: &Draw| frame.instances[d.instance as usize].style[0] == Style::Shell as u32 as f32;
        let shells: Vec<usize> = (0..translucent.len())
            .filter(|&i| is_shell(translucent[i]))
            .collect();
        assert_eq!(shells.len(), 2);
        assert_eq!(*shells.last().unwrap(), translucent.len() - 1);
        let y = |d: &Draw| frame.instances[d.instance as usize].translation[1];
        assert_eq!(
            y(translucent[shells[0]]),
            2.0,
            "the far robot's shell comes first"
        );
        // Everything before the far shell belongs to the far group (or the farther marker).
        for d in &translucent[..shells[0]] {
            assert!(d.group_distance >= translucent[shells[0]].group_distance);
        }
        assert!(camera.eye().y < 0.0);
    }

    #[test]
    fn trail_fades_with_age_and_stays_within_the_buffer() {
        let trail: Vec<([f64; 2], f32)> = (0..50_000)
            .map(|i| ([i as f64 * 1e-3, 0.0], 20.0 - i as f32 * 4e-4))
            .collect();
        let frame = build(&[pose([0.0, 0.0])], &trail);
        assert!(frame.lines.len() <= MAX_LINE_VERTICES);
        let first = frame.lines.first().unwrap().colour[3];
        let last_trail = frame.lines[frame.lines.len() - 7].colour[3];
        assert!(
            first < last_trail,
            "old trail alpha {first} ≥ new {last_trail}"
        );
        assert!(frame.instances.len() <= MAX_INSTANCES);
    }

    #[test]
    fn bad_numbers_do_not_reach_the_gpu_as_nan_geometry() {
        let mut robot = pose([f64::NAN, 0.0]);
        robot.position_m = [0.0, 0.0];
        let frame = build(
            &[robot],
            &[([f64::NAN, 1.0], 1.0), ([0.0, 0.0], 0.5), ([0.1, 0.0], 0.0)],
        );
        assert!(
            frame
                .lines
                .iter()
                .all(|v| v.position.iter().all(|c| c.is_finite()))
        );
        // The pendulum at a NaN tilt is left out rather than drawn with NaN vertices.
        assert!(!frame.draws.iter().any(|d| d.mesh == MeshKind::Cylinder
            && !frame.instances[d.instance as usize].translation[2].is_finite()));
    }

    #[test]
    fn path_is_rebuilt_only_when_its_key_changes() {
        let mut frame = SceneFrame::default();
        frame.set_path(1, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
        let n = frame.path.len();
        assert_eq!(n, 12);
        frame.set_path(1, [[0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(frame.path.len(), n);
        frame.set_path(2, [[0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(frame.path.len(), 6);
    }

    /// The floor falls towards its downhill direction by the slope, and stays level across it.
    #[test]
    fn the_floor_falls_towards_downhill() {
        let (slope, heading) = (0.1_f64, 0.7_f64);
        let floor = floor_rotation(slope, heading);
        let down = Vec3::new(heading.cos() as f32, heading.sin() as f32, 0.0);
        let across = Vec3::new(-down.y, down.x, 0.0);
        assert!((floor * down).z < 0.0);
        assert!(((floor * down).z + slope.sin() as f32).abs() < 1e-6);
        assert!((floor * across).z.abs() < 1e-6);
        assert!(((floor * Vec3::Z).z - slope.cos() as f32).abs() < 1e-6);
    }
}
