//! Real-time stepping with a fixed simulation step: a frame that took `f` seconds advances
//! the simulation by `f × speed`, in whole steps of `dt`, at most [`MAX_STEPS_PER_FRAME`].
//! The trajectory depends only on `dt`, never on the frame rate; a slow machine slows the
//! simulation down instead of freezing the page.

/// Most simulation steps one frame may take (≈ 5 ms of work natively).
pub const MAX_STEPS_PER_FRAME: u64 = 10_000;
/// Longest frame counted, s: a page drawn at 4 frames/s (a software renderer) still keeps
/// real time, and a tab that was hidden for a minute does not jump ahead.
pub const MAX_FRAME_SECS: f64 = 0.25;
/// Allowed playback speeds, × real time.
pub const SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.1..=10.0;

#[derive(Clone, Debug, PartialEq)]
pub struct Clock {
    pub playing: bool,
    /// Playback speed, × real time.
    pub speed: f64,
    /// Simulated time owed to the simulation, s (less than one step after each frame).
    backlog_secs: f64,
}

impl Default for Clock {
    fn default() -> Self {
        Self {
            playing: false,
            speed: 1.0,
            backlog_secs: 0.0,
        }
    }
}

impl Clock {
    pub fn new(playing: bool, speed: f64) -> Self {
        Self {
            playing,
            speed,
            backlog_secs: 0.0,
        }
    }

    /// How many steps of `dt_secs` to take for a frame that lasted `frame_secs`.
    pub fn steps_for_frame(&mut self, frame_secs: f64, dt_secs: f64) -> u64 {
        self.steps_for_frame_at(frame_secs, dt_secs, self.speed)
    }

    /// The same at `speed` instead of the clock's own (slowed down near events).
    pub fn steps_for_frame_at(&mut self, frame_secs: f64, dt_secs: f64, speed: f64) -> u64 {
        if !(self.playing && frame_secs.is_finite() && dt_secs > 0.0) {
            self.backlog_secs = 0.0;
            return 0;
        }
        self.backlog_secs += self.secs_for_frame(frame_secs, speed);
        let owed = (self.backlog_secs / dt_secs).floor();
        if owed > MAX_STEPS_PER_FRAME as f64 {
            // Too slow to keep up: drop the rest rather than accumulate it.
            self.backlog_secs = 0.0;
            MAX_STEPS_PER_FRAME
        } else {
            self.backlog_secs -= owed * dt_secs;
            owed as u64
        }
    }

    /// Simulated (or replayed) time for a frame that lasted `frame_secs` at `speed`, s: 0
    /// when paused or for a bad frame time.
    pub fn secs_for_frame(&self, frame_secs: f64, speed: f64) -> f64 {
        if !(self.playing && frame_secs.is_finite() && speed.is_finite()) {
            return 0.0;
        }
        let (lo, hi) = (*SPEED_RANGE.start(), *SPEED_RANGE.end());
        // Slowed down near events, the speed may go a decade below the slider's range.
        frame_secs.clamp(0.0, MAX_FRAME_SECS) * speed.clamp(lo / 10.0, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_add_up_to_real_time_times_speed() {
        let mut clock = Clock::new(true, 2.0);
        let total: u64 = (0..600)
            .map(|_| clock.steps_for_frame(1.0 / 60.0, 1e-3))
            .sum();
        assert!((19_999..=20_000).contains(&total), "{total}");
    }

    #[test]
    fn paused_or_bad_frames_take_no_steps() {
        let mut clock = Clock::default();
        assert_eq!(clock.steps_for_frame(0.016, 1e-3), 0);
        clock.playing = true;
        assert_eq!(clock.steps_for_frame(f64::NAN, 1e-3), 0);
        assert_eq!(clock.steps_for_frame(-1.0, 1e-3), 0);
        assert_eq!(
            clock.steps_for_frame(60.0, 1e-3),
            250,
            "a long pause counts as 0.25 s"
        );
    }

    /// The simulation advances in whole fixed steps, so the trajectory is bit-identical
    /// whatever the frame rate, regular or not.
    #[test]
    fn trajectory_does_not_depend_on_the_frame_rate() {
        use crate::sim::Simulation;
        use crate::sim::presets::preset;
        let mut scenario = preset("fig8-9-corrected").unwrap();
        scenario.duration_secs = 3.0;
        let run = |frame_secs: &dyn Fn(usize) -> f64| {
            let mut sim = Simulation::new(scenario.clone()).unwrap();
            let mut clock = Clock::new(true, 4.0);
            for frame in 0.. {
                if sim.is_done() {
                    break;
                }
                for _ in 0..clock.steps_for_frame(frame_secs(frame), scenario.dt_secs) {
                    if !sim.step().unwrap() {
                        break;
                    }
                }
            }
            sim.records()
                .iter()
                .map(|r| (r.t_secs.to_bits(), r.x, r.torque))
                .collect::<Vec<_>>()
        };
        let steady = run(&|_| 1.0 / 60.0);
        let fast = run(&|_| 1.0 / 144.0);
        let jittery = run(&|i| [0.004, 0.051, 0.017, 0.033, 0.09][i % 5]);
        assert_eq!(steady.len(), 3001);
        assert!(steady == fast && steady == jittery);
    }

    #[test]
    fn a_slow_machine_is_capped_not_frozen() {
        let mut clock = Clock::new(true, 10.0);
        assert_eq!(clock.steps_for_frame(0.2, 1e-5), MAX_STEPS_PER_FRAME);
        assert_eq!(clock.steps_for_frame(0.0, 1e-5), 0, "the excess is dropped");
    }
}
