//! Drive mode's stick: arrow keys or WASD, a gamepad's left stick, and the on-screen joystick
//! over the 3D view (for touch screens, and a mouse). The stick is in the floor's axes (up:
//! +Y, right: +X, as on the XY plot); it goes to the session only when it moves, so a
//! recorded drive plays on until the user takes the stick
//! ([`crate::sim::Simulation::steer`]).

use egui::{Key, Pos2, Rect, Sense, Vec2};

use crate::app::platform::marks;
use crate::app::session::Session;
use crate::sim::SimError;

/// A gamepad's stick within this of its centre counts as let go.
const DEAD_ZONE: f64 = 0.15;
/// Analogue sticks are rounded to a 1/this of full deflection, so that a hand's tremor does
/// not record a move every frame.
const STEPS: f64 = 20.0;
/// An analogue stick's moves are given at most this often, s of simulated time (the keys',
/// and letting go, at once): a run holds a bounded number of moves.
const ANALOGUE_INTERVAL_SECS: f64 = 0.1;
/// The on-screen joystick's radius and its margin from the view's corner, points.
const JOYSTICK_RADIUS: f32 = 44.0;
const JOYSTICK_MARGIN: f32 = 14.0;

/// The stick's sources and the last stick given to the session.
#[derive(Default)]
pub struct Steering {
    /// The on-screen joystick's deflection while it is held.
    joystick: Option<[f64; 2]>,
    /// A gamepad's stick as last read from the platform.
    gamepad: Option<[f64; 2]>,
    /// A gamepad's stick set from outside (the UI tests), read instead of the platform's.
    injected: Option<[f64; 2]>,
    /// The stick last given to the session, and the latest instant then, s.
    sent: [f64; 2],
    sent_at: Option<f64>,
}

impl Steering {
    /// Sets a gamepad's stick as a device would report it (axes in `[−1, 1]`, +Y down as
    /// gamepads report it), or lets the gamepad go: read instead of the platform's gamepad.
    pub fn inject_gamepad(&mut self, axes: Option<[f64; 2]>) {
        self.injected = axes;
    }

    /// Reads the platform's gamepad (`axes`: its left stick, +Y down) unless one is injected.
    pub fn read_gamepad(&mut self, axes: Option<[f64; 2]>) {
        self.gamepad = self.injected.or(axes);
    }

    /// The stick now, and whether it is analogue: the joystick while held, else a gamepad
    /// past its dead zone, else the keys.
    pub fn stick(&self, ctx: &egui::Context) -> ([f64; 2], bool) {
        if let Some(stick) = self.joystick {
            return (analogue(stick), true);
        }
        if let Some([x, y]) = self.gamepad.filter(|a| a[0].hypot(a[1]) > DEAD_ZONE) {
            return (analogue([x, -y]), true);
        }
        if ctx.egui_wants_keyboard_input() {
            return ([0.0; 2], false);
        }
        let held = |keys: [Key; 2]| ctx.input(|i| keys.iter().any(|&k| i.key_down(k)));
        let axis = |minus, plus| f64::from(u8::from(held(plus))) - f64::from(u8::from(held(minus)));
        let x = axis([Key::ArrowLeft, Key::A], [Key::ArrowRight, Key::D]);
        let y = axis([Key::ArrowDown, Key::S], [Key::ArrowUp, Key::W]);
        let length = x.hypot(y);
        if length > 1.0 {
            ([x / length, y / length], false)
        } else {
            ([x, y], false)
        }
    }

    /// Gives the session the stick when it moved since the last frame. Whether a driven run
    /// is shown (then the arrow keys are the stick's, not the timeline's).
    pub fn drive(&mut self, ctx: &egui::Context, session: &mut Session) -> Result<bool, SimError> {
        if session.simulation().drive().is_none() {
            self.sent = [0.0; 2];
            self.joystick = None;
            return Ok(false);
        }
        let (stick, analogue) = self.stick(ctx);
        let now = session.latest_time();
        let due = !analogue
            || self
                .sent_at
                .is_none_or(|at| now < at || now - at >= ANALOGUE_INTERVAL_SECS);
        if stick != self.sent && (due || stick == [0.0; 2]) {
            // Taking the stick of a paused run at its latest instant plays it.
            if stick != [0.0; 2] && session.is_live() && !session.is_playing() {
                session.set_playing(true);
            }
            // While the view is in the past nothing takes the stick: it is given again once
            // the view is live. A refused stick is said once.
            let taken = session.steer(stick);
            if !matches!(taken, Ok(false)) {
                (self.sent, self.sent_at) = (stick, Some(now));
            }
            taken?;
        }
        if stick != [0.0; 2] {
            ctx.request_repaint();
        }
        Ok(true)
    }

    /// The on-screen joystick in the bottom-left corner of `view` (the 3D view's rect): a
    /// ring with a knob that follows a finger or the mouse, back to the centre on release.
    pub fn joystick_ui(&mut self, ui: &mut egui::Ui, view: Rect) {
        let r = JOYSTICK_RADIUS;
        let centre = Pos2::new(
            view.left() + JOYSTICK_MARGIN + r,
            view.bottom() - JOYSTICK_MARGIN - r,
        );
        let rect = Rect::from_center_size(centre, Vec2::splat(2.0 * r));
        if !view.contains_rect(rect) {
            self.joystick = None;
            return;
        }
        let response = ui
            .interact(rect, egui::Id::unique("drive-joystick"), Sense::drag())
            .on_hover_text(
                "Drive: drag the knob (or use the arrow keys, WASD or a gamepad) to set the \
                 desired point's velocity; let go to stop",
            );
        marks::mark(ui.ctx(), "drive joystick", rect);
        self.joystick = response
            .interact_pointer_pos()
            .filter(|_| response.dragged() || response.is_pointer_button_down_on())
            .map(|p| {
                let d = (p - centre) / r;
                let [x, y] = [f64::from(d.x), f64::from(-d.y)];
                let length = x.hypot(y).max(1.0);
                [x / length, y / length]
            });
        let visuals = ui.visuals();
        let painter = ui.painter_at(rect.expand(2.0));
        let ring = visuals.widgets.inactive.fg_stroke;
        painter.circle(
            centre,
            r,
            visuals.extreme_bg_color.gamma_multiply(0.6),
            ring,
        );
        let [x, y] = self.joystick.unwrap_or(self.sent);
        let knob = centre + Vec2::new(x as f32, -y as f32) * (r - 14.0);
        let fill = if self.joystick.is_some() {
            visuals.selection.bg_fill
        } else {
            visuals.widgets.inactive.bg_fill
        };
        painter.circle(knob, 14.0, fill, ring);
    }
}

/// An analogue stick rounded to [`STEPS`] and no longer than 1.
fn analogue([x, y]: [f64; 2]) -> [f64; 2] {
    let round = |v: f64| {
        if v.is_finite() {
            // Exact steps (a quotient rounds once); `+ 0.0` turns −0 into 0.
            (v.clamp(-1.0, 1.0) * STEPS).round() / STEPS + 0.0
        } else {
            0.0
        }
    };
    let (x, y) = (round(x), round(y));
    let length = x.hypot(y);
    if length > 1.0 {
        [x / length, y / length]
    } else {
        [x, y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analogue_sticks_are_rounded_and_within_the_unit_disc() {
        assert_eq!(analogue([0.512, -0.049]), [0.5, -0.05]);
        let [x, y] = analogue([1.0, 1.0]);
        assert!((x.hypot(y) - 1.0).abs() < 1e-12);
        assert_eq!(analogue([f64::NAN, 0.3]), [0.0, 0.3]);
    }
}
