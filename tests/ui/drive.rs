//! Drive mode: the arrow keys, an (injected) gamepad and the 3D view's joystick steer the
//! desired point; a driven run replays from its share link bit for bit.

use super::*;
use egui::Key;
use sphere_lab::app::share::link::scenario_fragment;
use sphere_lab::sim::reference::PathShape;

/// The drive preset without its recorded moves, paused at its start.
fn undriven(h: &mut Harness<'_, SphereLabApp>) {
    h.state_mut()
        .session_mut()
        .load_preset("robust-drive")
        .unwrap();
    h.state_mut()
        .session_mut()
        .try_edit("reference.drive.commands", |d| {
            d.reference.drive.commands.clear()
        });
    h.run_steps(2);
    let draft = h.state().session().draft();
    assert_eq!(draft.reference.shape, PathShape::Driven);
    assert!(draft.reference.drive.commands.is_empty());
    assert!(!h.state().session().is_playing());
}

/// The shown run's history.
fn records<'a>(h: &'a Harness<'_, SphereLabApp>) -> &'a [StepRecord] {
    h.state().session().simulation().records()
}

fn desired(h: &Harness<'_, SphereLabApp>) -> nalgebra::Vector2<f64> {
    records(h).last().unwrap().reference_pos
}

fn robot(h: &Harness<'_, SphereLabApp>) -> nalgebra::Vector2<f64> {
    records(h).last().unwrap().position
}

/// Holding ↑ for 2 s plays the run and drives the desired point and the robot along +Y;
/// letting go stops the desired point; the arrows do not move the timeline meanwhile.
#[test]
fn arrow_keys_held_drive_the_robot() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    let start = (desired(&h), robot(&h));
    h.key_down(Key::ArrowUp);
    h.run_steps(20);
    h.key_up(Key::ArrowUp);
    h.run_steps(1);
    assert!(h.state().session().is_playing(), "the stick plays the run");
    assert!(h.state().session().is_live(), "the arrows did not seek");
    let t = time(&h);
    assert!((1.9..2.3).contains(&t), "{t}");
    let (d, r) = (desired(&h) - start.0, robot(&h) - start.1);
    assert!(d.y > 0.3 && d.x.abs() < 1e-9, "desired point moved {d}");
    assert!(r.y > 0.15, "robot moved {r}");
    let commands = &h.state().session().draft().reference.drive.commands;
    assert_eq!(commands.len(), 2, "{commands:?}");
    assert_eq!(commands[0].stick, [0.0, 1.0]);
    assert_eq!(commands[1].stick, [0.0, 0.0]);
    // Let go: the desired point comes to rest.
    h.run_steps(40);
    let v = records(&h).last().unwrap().reference_vel;
    assert!(v.norm() < 0.02, "{v}");
}

/// An injected gamepad's left stick steers like the keys (its +Y is down, as pads report
/// it), and a stick within the dead zone counts as let go.
#[test]
fn a_gamepad_stick_drives_the_robot() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    h.state_mut()
        .steering_mut()
        .inject_gamepad(Some([0.7, 0.0]));
    h.run_steps(20);
    assert!(desired(&h).x > 0.2, "{}", desired(&h));
    h.state_mut()
        .steering_mut()
        .inject_gamepad(Some([0.05, -0.08]));
    h.run_steps(2);
    let commands = &h.state().session().draft().reference.drive.commands;
    assert_eq!(commands.first().unwrap().stick, [0.7, 0.0]);
    assert_eq!(commands.last().unwrap().stick, [0.0, 0.0]);
    // Full stick down on the pad is −Y on the floor.
    h.state_mut()
        .steering_mut()
        .inject_gamepad(Some([0.0, 1.0]));
    h.run_steps(2);
    let commands = &h.state().session().draft().reference.drive.commands;
    assert_eq!(commands.last().unwrap().stick, [0.0, -1.0]);
}

/// The joystick in the 3D view's corner, held and dragged as a finger would, steers the
/// desired point that way; released, it stops.
#[test]
fn the_joystick_drives_the_robot() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    let ring = marked(&h.ctx, "drive joystick");
    assert!(ring.is_positive(), "the joystick is drawn: {ring:?}");
    let centre = ring.center();
    h.drag_at(centre);
    h.run_steps(1);
    for i in 1..=5 {
        h.hover_at(centre + egui::vec2(-ring.width() * 0.1 * i as f32, 0.0));
        h.run_steps(1);
    }
    h.run_steps(15);
    assert!(desired(&h).x < -0.1, "{}", desired(&h));
    assert!(desired(&h).y.abs() < 1e-9, "{}", desired(&h));
    h.drop_at(centre + egui::vec2(-ring.width() * 0.5, 0.0));
    h.run_steps(2);
    let commands = &h.state().session().draft().reference.drive.commands;
    assert_eq!(commands.last().unwrap().stick, [0.0, 0.0], "{commands:?}");
    assert!(
        commands.iter().any(|c| c.stick == [-1.0, 0.0]),
        "full stick left: {commands:?}"
    );
}

/// A run driven with the keys, opened from its share link, is the same run bit for bit.
#[test]
fn a_driven_run_replays_from_its_link() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    for key in [Key::ArrowUp, Key::ArrowLeft, Key::D] {
        h.key_down(key);
        h.run_steps(7);
        h.key_up(key);
        h.run_steps(3);
    }
    h.state_mut().session_mut().set_playing(false);
    let driven: Vec<_> = records(&h).iter().map(|r| r.x).collect();
    let fragment = scenario_fragment(h.state().session().draft(), false, None);
    let mut replay = linked(&fragment);
    replay.run_steps(1);
    replay
        .state_mut()
        .session_mut()
        .advance(driven.len() as u64 - 1);
    let replayed: Vec<_> = records(&replay).iter().map(|r| r.x).collect();
    assert!(driven.len() > 2500, "{}", driven.len());
    assert_eq!(driven, replayed);
}

/// Full stick on a gamepad in every direction, a new one every 0.5 s for 30 s: the robust
/// design keeps the pendulum down and the desired point never asks for more than the drive's
/// limit, which the feasibility line reports.
#[test]
fn full_stick_every_way_for_30_s_keeps_the_pendulum_down() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    for k in 0..60 {
        let angle = 2.4 * k as f64;
        // Gamepads report +Y down.
        h.state_mut()
            .steering_mut()
            .inject_gamepad(Some([angle.cos(), -angle.sin()]));
        h.run_steps(5);
    }
    let session = h.state().session();
    let sim = session.simulation();
    assert!(sim.time() >= 29.9, "{}", sim.time());
    let limit = sim.feasibility().planned_accel_mps2;
    assert!((limit - sim.scenario().drive_accel_limit_mps2()).abs() < 1e-12);
    let dt = sim.scenario().dt_secs;
    let peak = sim
        .records()
        .windows(2)
        .map(|w| ((w[1].reference_vel - w[0].reference_vel) / dt).norm())
        .fold(0.0, f64::max);
    assert!(peak <= limit * (1.0 + 1e-9), "asked {peak} of {limit} m/s²");
    let m = sim.metrics();
    assert_eq!(m.over_top_count, 0, "{m:?}");
    assert!(m.max_tilt_rad < sim.scenario().max_tilt_rad + 0.1, "{m:?}");
    let moves = session.draft().reference.drive.commands.len();
    assert!((50..=61).contains(&moves), "{moves} moves");
}

/// A stick held while the view is in the past steers nothing there, and takes effect once
/// the view is live again.
#[test]
fn a_stick_held_in_the_past_takes_effect_once_live() {
    let mut h = harness(AppOptions::default());
    undriven(&mut h);
    let _ = h.state_mut().session_mut().advance(1000);
    h.state_mut().session_mut().seek(0.5);
    h.key_down(Key::W);
    h.run_steps(2);
    assert!(
        h.state()
            .session()
            .draft()
            .reference
            .drive
            .commands
            .is_empty()
    );
    h.state_mut().session_mut().go_live();
    h.run_steps(2);
    h.key_up(Key::W);
    let commands = &h.state().session().draft().reference.drive.commands;
    assert_eq!(commands.first().map(|c| c.stick), Some([0.0, 1.0]));
    assert!(commands[0].time_secs >= 1.0, "{commands:?}");
}
