//! The orbit camera of the 3D view: it circles a target on or above the ground, never flips
//! through the poles and never goes below the ground.

use glam::{Mat4, Vec2, Vec3};

/// Lowest and highest elevation above the ground plane, rad.
pub const PITCH_RANGE_RAD: (f32, f32) = (0.06, 1.50);
/// Closest and farthest distance to the target, m.
pub const DISTANCE_RANGE_M: (f32, f32) = (0.4, 60.0);
/// Vertical field of view, rad.
pub const FOV_Y_RAD: f32 = 0.7;
/// How far the target may be panned from the origin, m (keeps the numbers finite).
const PAN_LIMIT_M: f32 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at, m (z is the height above the ground).
    pub target: Vec3,
    /// Azimuth of the eye around the target, from +X towards +Y, rad.
    pub yaw_rad: f32,
    /// Elevation of the eye above the horizontal through the target, rad.
    pub pitch_rad: f32,
    /// Eye to target, m.
    pub distance_m: f32,
    /// Keep the target on the robot.
    pub follow: bool,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::new(0.0, 0.0, 0.1),
            yaw_rad: -1.25,
            pitch_rad: 0.55,
            distance_m: 2.8,
            follow: false,
        }
    }
}

impl OrbitCamera {
    /// The default view, looking at `target`, keeping the follow setting.
    pub fn reset(&mut self, target: Vec3) {
        *self = Self {
            target,
            follow: self.follow,
            ..Self::default()
        };
    }

    /// Turns by a drag of `delta` pixels (right drags the scene to the right).
    pub fn orbit(&mut self, delta_px: Vec2) {
        if !delta_px.is_finite() {
            return;
        }
        self.yaw_rad = (self.yaw_rad - 0.008 * delta_px.x).rem_euclid(std::f32::consts::TAU);
        self.pitch_rad =
            (self.pitch_rad + 0.008 * delta_px.y).clamp(PITCH_RANGE_RAD.0, PITCH_RANGE_RAD.1);
    }

    /// Moves the target across the ground by a drag of `delta_px` in a view `height_px`
    /// tall, so that the ground under the pointer follows it.
    pub fn pan(&mut self, delta_px: Vec2, height_px: f32) {
        if !delta_px.is_finite() || !height_px.is_finite() || height_px <= 0.0 {
            return;
        }
        let metres_per_px = 2.0 * self.distance_m * (0.5 * FOV_Y_RAD).tan() / height_px;
        let (sin, cos) = self.yaw_rad.sin_cos();
        // Screen right and screen up projected on the ground.
        let right = Vec3::new(-sin, cos, 0.0);
        let forward = Vec3::new(-cos, -sin, 0.0);
        // Seen at an elevation, a step along the ground looks shorter vertically by sin(pitch).
        let along = delta_px.y / self.pitch_rad.sin().max(0.05);
        let shift = (-delta_px.x * right + along * forward) * metres_per_px;
        self.target = (self.target + shift).clamp(
            Vec3::new(-PAN_LIMIT_M, -PAN_LIMIT_M, 0.0),
            Vec3::new(PAN_LIMIT_M, PAN_LIMIT_M, PAN_LIMIT_M),
        );
    }

    /// Zooms by `factor` (> 1 comes closer), e.g. from the wheel or a pinch.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance_m =
                (self.distance_m / factor).clamp(DISTANCE_RANGE_M.0, DISTANCE_RANGE_M.1);
        }
    }

    /// Eye position, m.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target + self.distance_m * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// `clip_from_world` for a view of `aspect` = width / height (depth 0..1, as wgpu).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect.clamp(1e-3, 1e3)
        } else {
            1.0
        };
        let near = (0.02 * self.distance_m).max(0.005);
        let projection = Mat4::perspective_rh(FOV_Y_RAD, aspect, near, 400.0);
        projection * Mat4::look_at_rh(self.eye(), self.target, Vec3::Z)
    }
}

/// Where a world point lands in a view of `size_px`, pixels from the top left; `None` when
/// it is behind the eye.
pub fn project(clip_from_world: Mat4, point: Vec3, size_px: Vec2) -> Option<Vec2> {
    let clip = clip_from_world * point.extend(1.0);
    if clip.w <= 1e-6 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(Vec2::new(
        (ndc.x + 1.0) * 0.5 * size_px.x,
        (1.0 - ndc.y) * 0.5 * size_px.y,
    ))
}

/// The point of the ground (`z = 0` in the frame `clip_from_world` maps from) under the pixel
/// `screen` of a view of `size_px`; `None` when the ray from the eye misses the ground (the
/// pixel shows the sky).
pub fn ground_point(clip_from_world: Mat4, screen: Vec2, size_px: Vec2) -> Option<Vec3> {
    let ndc = Vec2::new(
        screen.x / size_px.x * 2.0 - 1.0,
        1.0 - screen.y / size_px.y * 2.0,
    );
    let world = clip_from_world.inverse();
    let near = world.project_point3(ndc.extend(0.0));
    let far = world.project_point3(ndc.extend(1.0));
    let dz = far.z - near.z;
    let s = -near.z / dz;
    (dz.abs() > 1e-9 && (0.0..=1.0).contains(&s)).then(|| near + s * (far - near))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ground_point_projects_back_to_its_pixel() {
        let camera = OrbitCamera::default();
        let size = Vec2::new(800.0, 600.0);
        let m = camera.clip_from_world(size.x / size.y);
        for point in [
            Vec3::ZERO,
            Vec3::new(0.7, -0.3, 0.0),
            Vec3::new(-1.5, 2.0, 0.0),
        ] {
            let pixel = project(m, point, size).unwrap();
            let back = ground_point(m, pixel, size).unwrap();
            assert!((back - point).length() < 1e-3, "{point} → {pixel} → {back}");
        }
        // Above the horizon the ray never meets the ground.
        assert_eq!(ground_point(m, Vec2::new(400.0, -5000.0), size), None);
    }

    #[test]
    fn never_flips_or_goes_below_the_ground() {
        let mut camera = OrbitCamera::default();
        for _ in 0..100 {
            camera.orbit(Vec2::new(37.0, 500.0));
            assert!(camera.pitch_rad <= PITCH_RANGE_RAD.1);
        }
        for _ in 0..100 {
            camera.orbit(Vec2::new(-11.0, -500.0));
            camera.zoom(0.5);
            assert!(
                camera.eye().z > 0.0,
                "eye below the ground: {}",
                camera.eye()
            );
        }
        assert_eq!(camera.distance_m, DISTANCE_RANGE_M.1);
        camera.orbit(Vec2::new(f32::NAN, f32::INFINITY));
        camera.zoom(f32::NAN);
        camera.pan(Vec2::splat(f32::NAN), 0.0);
        assert!(camera.eye().is_finite());
    }

    #[test]
    fn target_projects_to_the_centre_and_pan_follows_the_pointer() {
        let mut camera = OrbitCamera::default();
        let size = Vec2::new(800.0, 600.0);
        let m = camera.clip_from_world(size.x / size.y);
        let centre = project(m, camera.target, size).unwrap();
        assert!((centre - size / 2.0).length() < 1e-3);
        // After panning by d pixels, the point that was at the centre sits d pixels away
        // (exactly so for a top-down view; the default view is tilted, so approximately).
        let ground = Vec3::new(camera.target.x, camera.target.y, camera.target.z);
        camera.pitch_rad = PITCH_RANGE_RAD.1;
        camera.pan(Vec2::new(40.0, 0.0), size.y);
        let m = camera.clip_from_world(size.x / size.y);
        let moved = project(m, ground, size).unwrap();
        assert!((moved.x - (size.x / 2.0 + 40.0)).abs() < 1.0, "{moved}");
        assert!((moved.y - size.y / 2.0).abs() < 1.0, "{moved}");
        // A small vertical drag at the default elevation moves the ground point with it.
        let mut camera = OrbitCamera::default();
        let m = camera.clip_from_world(size.x / size.y);
        let before = project(m, ground, size).unwrap();
        camera.pan(Vec2::new(0.0, 10.0), size.y);
        let after = project(camera.clip_from_world(size.x / size.y), ground, size).unwrap();
        assert!(
            (after.y - before.y - 10.0).abs() < 1.0,
            "{before} → {after}"
        );
    }

    #[test]
    fn any_aspect_gives_a_finite_matrix() {
        let camera = OrbitCamera::default();
        for aspect in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e-9, 1e9, 1.6] {
            assert!(camera.clip_from_world(aspect).is_finite());
        }
    }
}
