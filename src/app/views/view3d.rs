//! The 3D view in the app: camera input, the overlay's toggles and labels, and the paint
//! callback that draws [`crate::render`]'s scene. Without a wgpu render state it says so and
//! shows a top-down sketch; the plots work either way.

use std::sync::Arc;

use eframe::egui_wgpu;
use egui::{Align2, Color32, FontId, Sense, Stroke, StrokeKind, Vec2};
use glam::{Vec3, vec2};
use web_time::Instant;

use crate::app::session::MAX_VARIANTS;
use crate::app::slots::COLOURS;
use crate::render::camera::{OrbitCamera, ground_point, project};
use crate::render::geometry::RollingShell;
use crate::render::gpu::{RenderStats, Renderer, SceneCallback};
use crate::render::scene::{self, RobotPose, SceneFrame, SceneInput};
use crate::sim::Simulation;
use crate::sim::model::velocity;

/// Most trail points drawn (the trail is subsampled to fit), and the points of the reference
/// path's ribbon; fewer when drawn lean, where each of the ribbon's triangles costs.
const TRAIL_POINTS: usize = 2000;
const PATH_POINTS: usize = 1500;
const LEAN_TRAIL_POINTS: usize = 600;
const LEAN_PATH_POINTS: usize = 500;

pub struct View3d {
    camera: OrbitCamera,
    /// The renderer's statistics and wgpu's state when it is installed, or why it is not.
    gpu: Result<(Arc<RenderStats>, egui_wgpu::RenderState), String>,
    /// Per variant slot (compare mode).
    shells: [ShellTracker; MAX_VARIANTS],
    robots: Vec<RobotPose>,
    frame: Arc<SceneFrame>,
    show_estimate: bool,
    show_torque: bool,
    /// How much trail is drawn, s.
    trail_secs: f32,
    trail: Vec<([f64; 2], f32)>,
    /// The shown run's floor, into the world (identity when flat).
    floor: glam::Quat,
    /// The view's rect in points (for the browser test's marker).
    pub rect: egui::Rect,
    /// The target's resolution as a share of the view's pixels per axis (lean drawing
    /// lowers it when frames are slow).
    pub scale: f32,
    /// Drawn lean ([`crate::app::platform::lean`]): said in the legend.
    pub lean: bool,
    /// The time and position of the edited run's robot as last drawn, s and m.
    pub shown: Option<(f64, [f64; 2])>,
    /// CPU time of building each frame's scene, ms (kept when timing frames).
    pub build_ms: Vec<f64>,
    /// A push asked for with the view's button or by dragging from the robot: its direction
    /// on the floor, rad, and impulse, N·s ([`Self::take_push`]).
    push_requested: Option<(f64, f64)>,
    /// Where a drag from the robot (a push being aimed) started, in points.
    push_drag: Option<egui::Pos2>,
    /// Where the robot's centre was drawn, in points (where a push drag starts).
    pub robot_at: Option<egui::Pos2>,
    /// Drags draw a path on the floor instead of orbiting or pushing.
    pub draw: bool,
    /// The user asked for less motion: a lesson's shot does not follow the robot.
    pub reduced_motion: bool,
    /// The floor points of the stroke being drawn, m.
    stroke: Vec<[f64; 2]>,
    /// A stroke drawn on the floor, m ([`Self::take_stroke`]).
    stroke_drawn: Option<Vec<[f64; 2]>>,
    /// Drive mode's stick: the joystick drawn in the view's corner, the keys and a gamepad.
    pub steering: super::steering::Steering,
}

/// The impulse of the 3D view's push button, N·s.
pub const LIVE_PUSH_NS: f64 = 1.0;
/// A push dragged from the robot: N·s per metre of floor from the robot to the release point,
/// and its least and largest impulse, N·s.
const DRAG_PUSH_NS_PER_M: f64 = 2.0;
const DRAG_PUSH_NS: (f64, f64) = (0.1, 5.0);
/// How near the robot's centre (points, beyond its drawn radius) a drag must start to push.
const DRAG_PUSH_GRAB: f32 = 12.0;

/// A run to show: its simulation, run number, variant slot, and the step shown.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// The simulation.
    pub sim: &'a Simulation,
    /// Its run number (a new one at every restart).
    pub run: u64,
    /// Its compare slot.
    pub slot: usize,
    /// The index of the record shown (the view time's).
    pub at: usize,
}

/// Steps between the stored orientations of a [`ShellTracker`].
const CHECKPOINT_STEPS: usize = 64;

/// The shell's orientation over the records of one run: stored every
/// [`CHECKPOINT_STEPS`] steps, so the orientation at any step costs at most that many
/// integration steps.
#[derive(Default)]
struct ShellTracker {
    run: u64,
    /// The orientation at steps 0, `CHECKPOINT_STEPS`, 2 × `CHECKPOINT_STEPS`, …
    checkpoints: Vec<RollingShell>,
}

impl ShellTracker {
    /// The orientation at record `at` of `sim` (run number `run`).
    fn at(&mut self, sim: &Simulation, run: u64, at: usize) -> RollingShell {
        let records = sim.records();
        let stored = self.checkpoints.len().saturating_sub(1) * CHECKPOINT_STEPS;
        if run != self.run || self.checkpoints.is_empty() || records.len() <= stored {
            *self = Self {
                run,
                checkpoints: vec![RollingShell::default()],
            };
        }
        let at = at.min(records.len().saturating_sub(1));
        let rho = sim.scenario().plant.shell_radius_m;
        let dt = sim.scenario().dt_secs;
        // Each recorded step rolls at its start velocity for one step.
        let roll = |mut shell: RollingShell, from: usize, to: usize| {
            for r in &records[from..to] {
                let v = velocity(&r.x, rho);
                shell.advance([v.x, v.y], rho, dt);
            }
            shell
        };
        while self.checkpoints.len() * CHECKPOINT_STEPS <= at {
            let from = (self.checkpoints.len() - 1) * CHECKPOINT_STEPS;
            let last = self.checkpoints[self.checkpoints.len() - 1];
            self.checkpoints
                .push(roll(last, from, from + CHECKPOINT_STEPS));
        }
        let base = at / CHECKPOINT_STEPS;
        roll(self.checkpoints[base], base * CHECKPOINT_STEPS, at)
    }
}

impl View3d {
    /// Installs the renderer when eframe runs on wgpu, drawn `lean` or not
    /// ([`Renderer::new`]).
    pub fn new(cc: &eframe::CreationContext<'_>, lean: bool) -> Self {
        let gpu = match &cc.wgpu_render_state {
            Some(state) => {
                let stats = Arc::<RenderStats>::default();
                let renderer = Renderer::new(
                    &state.device,
                    &state.adapter,
                    state.target_format,
                    lean,
                    Arc::clone(&stats),
                );
                state.renderer.write().callback_resources.insert(renderer);
                Ok((stats, state.clone()))
            }
            None => Err("no wgpu render state (it needs WebGPU, WebGL2 or a native GPU)".into()),
        };
        Self {
            camera: OrbitCamera::default(),
            gpu,
            shells: Default::default(),
            robots: Vec::with_capacity(MAX_VARIANTS),
            frame: Arc::default(),
            show_estimate: true,
            show_torque: false,
            trail_secs: 20.0,
            trail: Vec::new(),
            floor: glam::Quat::IDENTITY,
            rect: egui::Rect::NOTHING,
            scale: 1.0,
            lean,
            shown: None,
            build_ms: Vec::new(),
            push_requested: None,
            draw: false,
            reduced_motion: false,
            stroke: Vec::new(),
            stroke_drawn: None,
            steering: Default::default(),
            push_drag: None,
            robot_at: None,
        }
    }

    pub fn camera(&self) -> &OrbitCamera {
        &self.camera
    }

    /// Frames the view with `camera`, the estimate's ghost pendulum shown or not.
    pub fn frame(&mut self, camera: OrbitCamera, show_estimate: bool) {
        self.camera = OrbitCamera {
            // With reduced motion the camera never moves by itself (the user may still follow).
            follow: camera.follow && !self.reduced_motion,
            ..camera
        };
        self.show_estimate = show_estimate;
    }

    /// The renderer's statistics; `None` without a wgpu render state.
    pub fn render_stats(&self) -> Option<&RenderStats> {
        self.gpu.as_ref().ok().map(|(stats, _)| stats.as_ref())
    }

    /// Prints the scene build and GPU upload times per frame (`--frame-timing`).
    pub fn print_timing(&mut self) {
        crate::app::platform::diagnostics::print_timing("3D scene build", &mut self.build_ms);
        if let Some(mut prepare) = self.render_stats().and_then(|s| s.prepare_ms.lock().ok()) {
            crate::app::platform::diagnostics::print_timing("3D upload and encoding", &mut prepare);
        }
    }

    /// Draws `main` (the run being edited, with its trail and desired position) and the
    /// compared variants as ghost robots.
    pub fn view3d_ui(
        &mut self,
        ui: &mut egui::Ui,
        main: Shown<'_>,
        others: &[Shown<'_>],
        timing: bool,
    ) {
        let sim = main.sim;
        let size = ui.available_size().max(Vec2::ZERO);
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.rect = rect;
        let Some(record) = sim.records().get(main.at) else {
            return;
        };
        self.shown = Some((record.t_secs, [record.position.x, record.position.y]));
        super::describe::image(ui, &response, "3D view of the robot", || {
            super::describe::view3d(sim, record)
        });
        let robot_xy = [record.position.x, record.position.y];
        if let Err(why) = &self.gpu {
            sketch(ui, rect, sim, main.at);
            let mut note = ui.new_child(egui::UiBuilder::new().max_rect(rect.shrink(8.0)));
            note.colored_label(
                ui.visuals().warn_fg_color,
                format!("3D view unavailable: {why}. Top-down sketch instead; the plots work."),
            );
            return;
        }
        self.floor = floor_of(sim);
        let rho = sim.scenario().plant.shell_radius_m;
        let aim = if self.draw {
            self.draw_input(&response, rect);
            None
        } else {
            self.push_input(&response, rect, robot_xy, rho)
        };
        self.camera_input(ui, &response, rect);
        if self.camera.follow {
            // Look at the shell's centre.
            let rho = sim.scenario().plant.shell_radius_m as f32;
            self.camera.target =
                self.floor * Vec3::new(robot_xy[0] as f32, robot_xy[1] as f32, rho);
        }
        // Only the visible part is drawn: egui clamps the paint viewport to it.
        let rect = rect.intersect(ui.clip_rect());
        if !(rect.width() >= 1.0 && rect.height() >= 1.0) {
            return;
        }

        let started = Instant::now();
        self.build_frame(
            &main,
            others,
            rect.width() / rect.height(),
            ui.visuals().dark_mode,
        );
        if timing {
            self.build_ms.push(started.elapsed().as_secs_f64() * 1e3);
        }
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            SceneCallback {
                frame: Arc::clone(&self.frame),
                rect,
                scale: self.scale,
            },
        ));
        self.labels_ui(ui, rect);
        self.paint_stroke(ui, rect);
        if let Some((from, to, impulse)) = aim {
            let painter = ui.painter_at(rect);
            let colour = Color32::from_rgb(240, 150, 40);
            painter.arrow(from, to - from, egui::Stroke::new(3.0, colour));
            painter.text(
                to + Vec2::new(8.0, -8.0),
                Align2::LEFT_BOTTOM,
                format!("push {impulse:.1} N·s"),
                FontId::proportional(13.0),
                colour,
            );
        }
        self.overlay_ui(ui, rect, robot_xy);
    }

    /// Clip space from the floor's frame, for the view's `rect`: what the overlays drawn on the
    /// floor (ticks, the robot's centre, a push's target) project through.
    fn floor_clip(&self, rect: egui::Rect) -> glam::Mat4 {
        self.camera.clip_from_world(rect.width() / rect.height())
            * glam::Mat4::from_quat(self.floor)
    }

    /// The push asked for since the last call, if any, for the run to receive.
    pub fn take_push(&mut self) -> Option<crate::sim::world::PushConfig> {
        let (heading_rad, impulse_ns) = self.push_requested.take()?;
        Some(crate::sim::world::PushConfig {
            heading_rad,
            impulse_ns,
            ..Default::default()
        })
    }

    /// The path drawn on the floor since the last call, if any.
    pub fn take_stroke(&mut self) -> Option<super::plots::Stroke> {
        let stroke = self.stroke_drawn.take()?;
        Some(super::plots::Stroke::new(&stroke))
    }

    /// With [`Self::draw`] on, a primary drag draws a stroke on the floor; on release it is
    /// [`Self::take_stroke`]'s and drawing ends.
    fn draw_input(&mut self, response: &egui::Response, rect: egui::Rect) {
        if response.drag_started_by(egui::PointerButton::Primary) {
            self.stroke.clear();
        }
        let size = glam::vec2(rect.width(), rect.height());
        let clip = self.floor_clip(rect);
        if response.dragged_by(egui::PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
            && let Some(ground) =
                ground_point(clip, glam::vec2(p.x - rect.min.x, p.y - rect.min.y), size)
        {
            let point = [f64::from(ground.x), f64::from(ground.y)];
            if self.stroke.last() != Some(&point) {
                self.stroke.push(point);
            }
        }
        if response.drag_stopped() && self.stroke.len() > 1 {
            self.stroke_drawn = Some(std::mem::take(&mut self.stroke));
            self.draw = false;
        }
    }

    /// The stroke being drawn, on the floor.
    fn paint_stroke(&self, ui: &egui::Ui, rect: egui::Rect) {
        if self.stroke.len() < 2 {
            return;
        }
        let size = glam::vec2(rect.width(), rect.height());
        let clip = self.floor_clip(rect);
        let points: Vec<egui::Pos2> = self
            .stroke
            .iter()
            .filter_map(|p| project(clip, Vec3::new(p[0] as f32, p[1] as f32, 0.0), size))
            .map(|p| rect.min + Vec2::new(p.x, p.y))
            .collect();
        let colour = Color32::from_rgb(200, 60, 200);
        ui.painter_at(rect)
            .add(egui::Shape::line(points, egui::Stroke::new(3.0, colour)));
    }

    /// The push aimed by a drag from the robot: starts when a primary drag begins on the
    /// robot (then the drag does not orbit), and on release asks for a push towards the
    /// floor point under the pointer, [`DRAG_PUSH_NS_PER_M`] per metre from the robot. While
    /// aiming, returns the arrow to draw (robot, pointer, in points) and its impulse.
    fn push_input(
        &mut self,
        response: &egui::Response,
        rect: egui::Rect,
        robot_xy: [f64; 2],
        rho: f64,
    ) -> Option<(egui::Pos2, egui::Pos2, f64)> {
        let size = glam::vec2(rect.width(), rect.height());
        let clip = self.floor_clip(rect);
        let centre = Vec3::new(robot_xy[0] as f32, robot_xy[1] as f32, rho as f32);
        self.robot_at = project(clip, centre, size).map(|p| rect.min + Vec2::new(p.x, p.y));
        let Some(at) = self.robot_at else {
            self.push_drag = None;
            return None;
        };
        let rim = project(clip, centre + Vec3::new(0.0, 0.0, rho as f32), size)
            .map_or(0.0, |p| (rect.min + Vec2::new(p.x, p.y) - at).length());
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(origin) = response.interact_pointer_pos()
            && (origin - at).length() <= rim + DRAG_PUSH_GRAB
        {
            self.push_drag = Some(origin);
        }
        self.push_drag?;
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        let aimed = pointer.and_then(|p| {
            let local = p - rect.min;
            let ground = ground_point(clip, glam::vec2(local.x, local.y), size)?;
            let (dx, dy) = (
                f64::from(ground.x) - robot_xy[0],
                f64::from(ground.y) - robot_xy[1],
            );
            let impulse = (DRAG_PUSH_NS_PER_M * dx.hypot(dy)).clamp(DRAG_PUSH_NS.0, DRAG_PUSH_NS.1);
            Some((p, dy.atan2(dx), impulse))
        });
        if response.drag_stopped() || !response.dragged() {
            self.push_drag = None;
            if let Some((_, heading, impulse)) = aimed {
                self.push_requested = Some((heading, impulse));
            }
            return None;
        }
        aimed.map(|(p, _, impulse)| (at, p, impulse))
    }

    /// Draws the first frame's scene once, before the first frame is laid out
    /// ([`Renderer::warm_up`]), at the shape of a usual view.
    pub fn warm_up(&mut self, main: Shown<'_>, others: &[Shown<'_>], dark: bool) {
        let Ok((_, state)) = &self.gpu else { return };
        let state = state.clone();
        self.build_frame(&main, others, 16.0 / 10.0, dark);
        if let Some(renderer) = state
            .renderer
            .write()
            .callback_resources
            .get_mut::<Renderer>()
        {
            renderer.warm_up(&state.device, &state.queue, &self.frame);
        }
    }

    /// Builds the scene of `main` with its trail and desired position, and the compared
    /// variants as ghosts, for a view of `aspect` (width over height).
    fn build_frame(&mut self, main: &Shown<'_>, others: &[Shown<'_>], aspect: f32, dark: bool) {
        let sim = main.sim;
        let Some(record) = sim.records().get(main.at) else {
            return;
        };
        self.collect_trail(sim, main.at);
        self.robots.clear();
        let compared = !others.is_empty();
        for (shown, ghost) in std::iter::once((main, false)).chain(others.iter().map(|o| (o, true)))
        {
            let tint = if compared {
                let [r, g, b, _] = COLOURS[shown.slot % MAX_VARIANTS].to_normalized_gamma_f32();
                [r, g, b]
            } else {
                scene::BLUE
            };
            let shell = self.shells[shown.slot % MAX_VARIANTS].at(shown.sim, shown.run, shown.at);
            if let Some(pose) = self.pose(shown, shell, tint, ghost) {
                self.robots.push(pose);
            }
        }
        let frame = Arc::make_mut(&mut self.frame);
        let run = main.run;
        let duration = sim.scenario().duration_secs;
        let reference = sim.reference();
        let points = if self.lean {
            LEAN_PATH_POINTS
        } else {
            PATH_POINTS
        };
        // A driven run has no path: the trail shows where it went.
        let points = if sim.drive().is_some() { 0 } else { points };
        frame.set_path(
            run,
            (0..=points).filter(|_| points > 0).map(|i| {
                let p = reference.path(duration * i as f64 / points as f64).pos;
                [p.x, p.y]
            }),
        );
        frame.build(&SceneInput {
            camera: &self.camera,
            aspect,
            dark,
            robots: &self.robots,
            desired_m: Some([record.reference_pos.x, record.reference_pos.y]),
            trail: &self.trail,
            trail_secs: self.trail_secs,
            floor: self.floor,
        });
    }

    /// How `shown`'s robot is drawn at its step; `None` before its first step.
    fn pose(
        &self,
        shown: &Shown<'_>,
        shell: RollingShell,
        tint: [f32; 3],
        ghost: bool,
    ) -> Option<RobotPose> {
        let sim = shown.sim;
        let record = sim.records().get(shown.at)?;
        let plant = &sim.scenario().plant;
        let limit = sim.scenario().controller.torque_limit_nm;
        let j = sim.j_at_rest();
        let (tilt, tilt_hat) = (record.tilt(), record.tilt_hat());
        Some(RobotPose {
            position_m: [record.position.x, record.position.y],
            radius_m: plant.shell_radius_m,
            orientation: shell.orientation,
            pendulum_length_m: plant.pendulum_length_m,
            tilt_rad: [tilt.x, tilt.y],
            tilt_estimate_rad: (self.show_estimate && !ghost).then_some([tilt_hat.x, tilt_hat.y]),
            torque_push: (self.show_torque && !ghost).then(|| {
                let share = |i: usize| record.torque[i] / limit * j[i].signum();
                [share(0), share(1)]
            }),
            tint,
            ghost,
        })
    }

    fn camera_input(&mut self, ui: &egui::Ui, response: &egui::Response, rect: egui::Rect) {
        let delta = response.drag_delta();
        let to_glam = |v: Vec2| vec2(v.x, v.y);
        let shift = ui.input(|i| i.modifiers.shift);
        if self.push_drag.is_some() || self.draw {
            // Aiming a push or drawing: the drag is theirs, not the camera's.
        } else if response.dragged_by(egui::PointerButton::Primary) && !shift {
            self.camera.orbit(to_glam(delta));
        } else if response.dragged() {
            self.camera.follow = false;
            self.camera.pan(to_glam(delta), rect.height());
        }
        if response.has_focus() {
            // The arrows are the view's, not egui's way to the next widget.
            let arrows = egui::EventFilter {
                horizontal_arrows: true,
                vertical_arrows: true,
                ..Default::default()
            };
            ui.memory_mut(|m| m.set_focus_lock_filter(response.id, arrows));
            // The keyboard's way: the arrows orbit (shift: pan), + and − zoom; Tab and Escape
            // leave the view.
            let step = 12.0;
            let keys = [
                (egui::Key::ArrowLeft, vec2(-step, 0.0)),
                (egui::Key::ArrowRight, vec2(step, 0.0)),
                (egui::Key::ArrowUp, vec2(0.0, -step)),
                (egui::Key::ArrowDown, vec2(0.0, step)),
            ];
            for (key, by) in keys {
                if ui.input(|i| i.key_pressed(key)) {
                    if shift {
                        self.camera.follow = false;
                        self.camera.pan(by, rect.height());
                    } else {
                        self.camera.orbit(by);
                    }
                }
            }
            let zoom_in =
                ui.input(|i| i.key_pressed(egui::Key::Plus) || i.key_pressed(egui::Key::Equals));
            let zoom_out = ui.input(|i| i.key_pressed(egui::Key::Minus));
            if zoom_in || zoom_out {
                self.camera.zoom(if zoom_in { 1.25 } else { 0.8 });
            }
        }
        if response.hovered() || response.dragged() {
            let (scroll, zoom, touch) =
                ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta(), i.multi_touch()));
            self.camera.zoom((scroll * 0.003).exp() * zoom);
            if let Some(touch) = touch.filter(|t| t.num_touches >= 2) {
                self.camera.follow = false;
                self.camera
                    .pan(to_glam(touch.translation_delta), rect.height());
            }
        }
    }

    /// Axis names and metre ticks on the ground, drawn by egui over the scene.
    fn labels_ui(&self, ui: &egui::Ui, rect: egui::Rect) {
        // The ticks lie on the floor: project them from its frame.
        let clip = self.floor_clip(rect);
        let size = vec2(rect.width(), rect.height());
        let painter = ui.painter_at(rect);
        let weak = ui.visuals().weak_text_color();
        let target = self.floor.inverse() * self.camera.target;
        let (cx, cy) = (target.x.round(), target.y.round());
        let label = |point: Vec3, text: String, colour: Color32, font: f32| {
            if let Some(p) = project(clip, point, size) {
                let pos = rect.min + Vec2::new(p.x, p.y);
                if rect.shrink(4.0).contains(pos) {
                    painter.text(
                        pos,
                        Align2::CENTER_CENTER,
                        text,
                        FontId::proportional(font),
                        colour,
                    );
                }
            }
        };
        for k in -3..=3 {
            let (x, y) = (cx + k as f32, cy + k as f32);
            label(Vec3::new(x, -0.08, 0.0), format!("{x:.0}"), weak, 11.0);
            label(Vec3::new(-0.08, y, 0.0), format!("{y:.0}"), weak, 11.0);
        }
        let red = Color32::from_rgb(220, 70, 60);
        let green = Color32::from_rgb(50, 170, 80);
        label(Vec3::new(cx + 3.5, 0.0, 0.0), "X [m]".into(), red, 14.0);
        label(Vec3::new(0.0, cy + 3.5, 0.0), "Y [m]".into(), green, 14.0);
    }

    fn overlay_ui(&mut self, ui: &mut egui::Ui, rect: egui::Rect, robot_xy: [f64; 2]) {
        let mut overlay = ui.new_child(
            egui::UiBuilder::new()
                .max_rect(rect.shrink(6.0))
                .layout(egui::Layout::left_to_right(egui::Align::Min).with_main_wrap(true)),
        );
        overlay
            .checkbox(&mut self.camera.follow, "Follow")
            .on_hover_text("Keep the camera on the robot");
        overlay
            .checkbox(&mut self.show_estimate, "Estimate")
            .on_hover_text("Ghost pendulum (cyan) at the observer's estimate of the tilts");
        overlay.checkbox(&mut self.show_torque, "Torque")
            .on_hover_text("Arrows: each axis' torque as a share of the limit, pointing the way it pushes the robot");
        if overlay
            .button("Reset view")
            .on_hover_text("Drag: orbit · right-drag or shift-drag: pan · wheel or pinch: zoom")
            .clicked()
        {
            let target = Vec3::new(robot_xy[0] as f32, robot_xy[1] as f32, 0.1);
            self.camera.reset(target);
        }
        if overlay
            .button("Push")
            .on_hover_text(format!(
                "Push the robot away from you, {LIVE_PUSH_NS} N·s over 0.1 s, now (or drag from \
                 the robot to aim a push: {DRAG_PUSH_NS_PER_M} N·s per metre): the push joins the \
                 scenario (World → pushes), so replays and links repeat it"
            ))
            .clicked()
        {
            // Away from the viewer: the camera's looking direction on the floor.
            let look = self.floor.inverse() * (self.camera.target - self.camera.eye());
            self.push_requested = Some((f64::from(look.y.atan2(look.x)), LIVE_PUSH_NS));
        }
        overlay
            .toggle_value(&mut self.draw, "Draw a path")
            .on_hover_text(
                "Drag on the floor: the robot follows a loop round, an open stroke there and back",
            );
        let drawing = match (self.lean, self.scale < 1.0) {
            (false, _) => "",
            (true, false) => " · lean drawing (software renderer)",
            (true, true) => " · lean drawing, ½ resolution (software renderer)",
        };
        ui.painter().text(
            rect.left_bottom() + Vec2::new(8.0, -6.0),
            Align2::LEFT_BOTTOM,
            format!(
                "pendulum (orange) · estimate (cyan) · desired G_d (red) · trail (blue){drawing}"
            ),
            FontId::proportional(11.0),
            ui.visuals().weak_text_color(),
        );
    }

    /// The robot's `trail_secs` of positions up to record `at` with their ages, subsampled
    /// to [`TRAIL_POINTS`] ([`LEAN_TRAIL_POINTS`] when lean).
    fn collect_trail(&mut self, sim: &Simulation, at: usize) {
        self.trail.clear();
        let records = &sim.records()[..sim.records().len().min(at + 1)];
        let Some(last) = records.last() else { return };
        let dt = sim.scenario().dt_secs;
        let span = ((f64::from(self.trail_secs) / dt).ceil() as usize).min(records.len());
        let recent = &records[records.len() - span..];
        let most = if self.lean {
            LEAN_TRAIL_POINTS
        } else {
            TRAIL_POINTS
        };
        let stride = recent.len().div_ceil(most).max(1);
        let age = |t: f64| (last.t_secs - t) as f32;
        self.trail.extend(
            recent
                .iter()
                .step_by(stride)
                .map(|r| ([r.position.x, r.position.y], age(r.t_secs))),
        );
        self.trail.push(([last.position.x, last.position.y], 0.0));
    }
}

/// Top-down sketch for when there is no GPU: the robot at the centre, its pendulum and the
/// desired position.
fn sketch(ui: &egui::Ui, rect: egui::Rect, sim: &Simulation, at: usize) {
    let painter = ui.painter_at(rect);
    painter.rect_stroke(
        rect,
        4.0,
        ui.visuals().widgets.noninteractive.bg_stroke,
        StrokeKind::Inside,
    );
    let Some(record) = sim.records().get(at) else {
        return;
    };
    let scale = 0.25 * rect.width().min(rect.height()).max(1.0);
    let centre = rect.center();
    let to_screen = |p: nalgebra::Vector2<f64>| {
        let d = (p - record.position) * f64::from(scale);
        centre + Vec2::new(d.x as f32, -d.y as f32)
    };
    let red = Color32::from_rgb(220, 80, 80);
    let blue = Color32::from_rgb(90, 140, 220);
    let orange = Color32::from_rgb(240, 170, 60);
    let radius = (sim.scenario().plant.shell_radius_m as f32 * scale).max(2.0);
    let desired = to_screen(record.reference_pos);
    painter.line_segment([centre, desired], Stroke::new(1.0, red));
    painter.circle_stroke(desired, 4.0, Stroke::new(1.5, red));
    painter.circle(
        centre,
        radius,
        blue.gamma_multiply(0.25),
        Stroke::new(1.5, blue),
    );
    let tilt = record.tilt();
    let h = sim.scenario().plant.pendulum_length_m as f32 * scale;
    // docs/errata.md §7: the bob sits at (h sin δx, −h sin δy) from the shell centre (y up
    // on screen).
    let bob = centre + Vec2::new(h * tilt.x.sin() as f32, h * tilt.y.sin() as f32);
    painter.line_segment([centre, bob], Stroke::new(2.0, orange));
    painter.circle_filled(bob, (radius * 0.25).max(2.0), orange);
}

/// The rotation of `sim`'s floor into the world (identity on the paper's flat floor).
fn floor_of(sim: &Simulation) -> glam::Quat {
    let world = &sim.scenario().world;
    scene::floor_rotation(world.slope_rad, world.downhill_heading_rad)
}
