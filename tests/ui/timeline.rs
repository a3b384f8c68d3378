//! The timeline: the recorded past, replay and branching, events, and clips.

use super::*;
use sphere_lab::app::share::clips::ClipSpec;
use sphere_lab::app::share::video::ClipFormat;

/// The timeline's track, and the x of time `t_secs` on it.
fn track(h: &Harness<'_, SphereLabApp>) -> egui::Rect {
    h.get_by_label("timeline").rect()
}

fn x_of(h: &Harness<'_, SphereLabApp>, t_secs: f64) -> f32 {
    let rect = track(h);
    let latest = h.state().session().latest_time();
    rect.left() + (t_secs / latest) as f32 * rect.width()
}

/// The record the edited run shows now.
fn shown(h: &Harness<'_, SphereLabApp>) -> sphere_lab::sim::record::StepRecord {
    let session = h.state().session();
    session.simulation().records()[session.shown_index(session.active())]
}

/// Dragging the timeline shows that instant everywhere from the history: the 3D pose, the
/// robot marker and the readout are the record's at that time; Home and End go to the ends;
/// nothing is simulated meanwhile.
#[test]
fn the_timeline_shows_the_recorded_past() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 4.0,
        ..AppOptions::default()
    });
    h.run_steps(3);
    let latest = h.state().session().latest_time();
    let records = h.state().session().simulation().records().len();
    let y = track(&h).center().y;
    h.drag_at(egui::pos2(x_of(&h, 3.0), y));
    h.run_steps(1);
    for t in [2.5, 2.0, 1.5] {
        h.hover_at(egui::pos2(x_of(&h, t), y));
        h.run_steps(1);
    }
    h.drop_at(egui::pos2(x_of(&h, 1.5), y));
    h.run_steps(2);
    let session = h.state().session();
    let t = session.view_time();
    assert!((t - 1.5).abs() < 0.05, "dragged to {t}");
    assert!(!session.is_live() && !session.is_playing());
    assert_eq!(
        session.latest_time(),
        latest,
        "viewing the past never simulates"
    );
    assert_eq!(session.simulation().records().len(), records);
    let r = shown(&h);
    assert!((r.t_secs - t).abs() <= 1e-3 + 1e-9);
    let (drawn_t, drawn_xy) = h.state().view3d().shown.unwrap();
    assert_eq!(drawn_t, r.t_secs, "the 3D view draws the instant");
    assert_eq!(drawn_xy, [r.position.x, r.position.y]);
    let readout = format!(
        "at {:.3} s: e = ({:+.2e}",
        r.t_secs,
        r.position.x - r.path_pos.x
    );
    assert!(h.query_by_label_contains(&readout).is_some(), "{readout}");

    h.key_press(egui::Key::Home);
    h.run_steps(1);
    assert_eq!(h.state().session().view_time(), 0.0);
    assert_eq!(shown(&h).t_secs, 0.0);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    assert!((h.state().session().view_time() - 0.01).abs() < 1e-12);
    h.key_press(egui::Key::End);
    h.run_steps(1);
    assert!(h.state().session().is_live());
    assert_eq!(shown(&h).t_secs, latest);
}

/// Play from the past replays the recorded history untouched, then simulates on.
#[test]
fn play_from_the_past_replays_then_goes_on() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 1.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    let history: Vec<_> = h.state().session().simulation().records().to_vec();
    h.state_mut().session_mut().seek(0.9);
    h.state_mut().session_mut().set_speed(0.2);
    h.state_mut().session_mut().set_playing(true);
    let mut seen = Vec::new();
    for _ in 0..200 {
        h.run_steps(1);
        let session = h.state().session();
        if session.is_live() {
            break;
        }
        assert_eq!(session.latest_time(), 1.0, "replaying does not simulate");
        seen.push(shown(&h));
    }
    assert!(seen.len() > 2, "the replay took frames");
    for r in &seen {
        let k = (r.t_secs / 1e-3).round() as usize;
        assert_eq!(r, &history[k], "replayed values are the recorded ones");
    }
    for _ in 0..10 {
        h.run_steps(1);
    }
    let session = h.state().session();
    assert!(session.latest_time() > 1.0, "then it simulates on");
    assert_eq!(session.simulation().records()[..history.len()], history[..]);
}

/// "Continue from here" replays the run exactly up to the instant shown, drops the rest
/// (and says so), and goes on with the gains edited meanwhile.
#[test]
fn continuing_from_the_past_branches_the_run() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 2.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    // A live edit during the run, then more run: the replay must apply it at its step.
    h.state_mut()
        .session_mut()
        .try_edit("controller.smc.lambda[0]", |d| {
            d.controller.smc.lambda[0] = 30.0
        });
    h.state_mut().session_mut().advance(500);
    let history: Vec<_> = h.state().session().simulation().records().to_vec();
    h.state_mut().session_mut().seek(2.3);
    h.run_steps(1);
    h.state_mut()
        .session_mut()
        .try_edit("controller.smc.lambda[0]", |d| {
            d.controller.smc.lambda[0] = 20.0
        });
    h.run_steps(1);
    h.get_by_label("Continue from here with the current gains")
        .click();
    h.run_steps(2);
    let session = h.state().session();
    assert!(session.is_live() && !session.is_playing());
    let records = session.simulation().records();
    assert_eq!(records.len(), 2301);
    assert_eq!(
        records[..],
        history[..2301],
        "the history up to the instant, exactly"
    );
    assert_eq!(
        session.simulation().scenario().controller.smc.lambda[0],
        20.0
    );
    let texts = notice_texts(&h);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("Continued from t = 2.300 s")
                && t.contains("0.200 s recorded after it were dropped")),
        "{texts:?}"
    );
    h.state_mut().session_mut().advance(10);
    assert_ne!(
        h.state().session().simulation().records()[2305].torque,
        history[2305].torque,
        "it goes on with the new gain"
    );
}

/// An event's marker on the timeline (and the event in the status bar) jumps to that
/// event's step, paused; a link can carry the instant.
#[test]
fn events_on_the_timeline_jump_to_their_step() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-printed".into()),
        warm_start_secs: 0.5,
        ..AppOptions::default()
    });
    h.run_steps(2);
    let over_top = h
        .state()
        .session()
        .events()
        .iter()
        .find(|e| matches!(e.kind, sphere_lab::sim::record::EventKind::OverTop { .. }))
        .cloned()
        .expect("the printed design throws the pendulum over the top");
    let y = track(&h).center().y;
    let near = egui::pos2(x_of(&h, over_top.t_secs) + 2.0, y);
    h.drag_at(near);
    h.run_steps(1);
    h.drop_at(near);
    h.run_steps(2);
    let session = h.state().session();
    assert!(!session.is_playing());
    assert_eq!(session.view_time(), over_top.t_secs);
    assert_eq!(shown(&h).t_secs, over_top.t_secs);
    // The status bar's latest event, clicked, shows its instant too.
    h.key_press(egui::Key::End);
    h.run_steps(1);
    let latest = h
        .state()
        .session()
        .events()
        .iter()
        .rev()
        .find(|e| {
            use sphere_lab::sim::record::EventKind::*;
            matches!(
                e.kind,
                OverTop { .. } | PastHorizontal { .. } | JNearZero { .. }
            )
        })
        .cloned()
        .unwrap();
    h.get_by_label(&latest.message()).click();
    h.run_steps(2);
    assert_eq!(h.state().session().view_time(), latest.t_secs);

    let h = linked(&format!("preset=fig4-7-printed&t={}", over_top.t_secs));
    let session = h.state().session();
    assert!((session.view_time() - over_top.t_secs).abs() < 1e-9);
    assert!(!session.is_playing());
}

/// Records a clip of the 3D view at 30 frames/s from `from` to `to` s of the history, in
/// `format`; returns the file's name and bytes.
fn record_clip(format: ClipFormat, from: f64, to: f64) -> (String, Vec<u8>) {
    record(ClipSpec {
        from_secs: from,
        to_secs: to,
        format,
        ..ClipSpec::default()
    })
}

/// Records `spec` from the history of the corrected figs. 4–7 run.
fn record(spec: ClipSpec) -> (String, Vec<u8>) {
    let to = spec.to_secs;
    let saves = Saves::default();
    let files = std::sync::Arc::clone(&saves.0);
    let options = AppOptions {
        fresh: true,
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: to + 0.5,
        ..AppOptions::default()
    };
    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .wgpu()
        .build_eframe(move |cc| SphereLabApp::new(cc, Box::new(saves), options));
    h.run_steps(2);
    h.state_mut().start_recording(spec).unwrap();
    for _ in 0..(spec.frames() + 40) {
        h.run_steps(1);
        if h.state().recording().is_none() {
            break;
        }
    }
    assert!(h.state().recording().is_none(), "the clip finished");
    assert_eq!(
        h.state().session().latest_time(),
        to + 0.5,
        "recording never simulates"
    );
    let files = files.lock().unwrap();
    let notices = notice_texts(&h);
    files
        .last()
        .unwrap_or_else(|| panic!("not saved: {notices:?}"))
        .clone()
}

/// A clip is rendered frame by frame from the history: 60 frames of the 3D view's size that a
/// standard decoder reads, showing motion, the same file every time.
#[test]
fn a_clip_of_the_history_is_frame_accurate() {
    use image::AnimationDecoder;
    let (name, file) = record_clip(ClipFormat::Apng, 0.5, 2.5);
    assert_eq!(name, "sphere-lab-fig4-7-corrected-clip.png");
    let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&file)).unwrap();
    let frames: Vec<_> = decoder
        .apng()
        .unwrap()
        .into_frames()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 60);
    let (w, h) = frames[0].buffer().dimensions();
    assert!(w > 300 && h > 200, "{w}×{h}: the 3D view");
    assert!(frames.iter().all(|f| f.buffer().dimensions() == (w, h)));
    assert_ne!(frames[0].buffer(), frames[59].buffer(), "the robot moves");
    assert_eq!(
        record_clip(ClipFormat::Apng, 0.5, 2.5).1,
        file,
        "frame-accurate: the same clip every time"
    );
}

/// A 4 s clip as an MP4 video: an independent reader finds its 120 frames of the 3D view's
/// size (even sides) over 4 s, and it is at most a tenth of the animated PNG of the same frames.
#[test]
fn a_video_clip_is_an_mp4_a_tenth_of_the_png() {
    let (name, video) = record_clip(ClipFormat::Mp4, 1.0, 5.0);
    assert_eq!(name, "sphere-lab-fig4-7-corrected-clip.mp4");
    let size = video.len() as u64;
    let reader = mp4::Mp4Reader::read_header(std::io::Cursor::new(&video), size).unwrap();
    assert_eq!(reader.duration(), std::time::Duration::from_secs(4));
    let track = &reader.tracks()[&1];
    assert_eq!(track.media_type().unwrap(), mp4::MediaType::H264);
    assert_eq!(reader.sample_count(1).unwrap(), 120);
    let (w, h) = (track.width(), track.height());
    assert!(
        w > 300 && h > 200 && w.is_multiple_of(2) && h.is_multiple_of(2),
        "{w}×{h}"
    );
    let (_, png) = record_clip(ClipFormat::Apng, 1.0, 5.0);
    let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&png)).unwrap();
    let (pw, ph) = image::ImageDecoder::dimensions(&decoder);
    assert_eq!(
        (pw - pw % 2, ph - ph % 2),
        (u32::from(w), u32::from(h)),
        "the same frames"
    );
    assert!(
        video.len() * 10 <= png.len(),
        "MP4 {} bytes against APNG {} bytes",
        video.len(),
        png.len()
    );
}

/// The caption burns the time, the scenario and the tracking error into the 3D view's top-left
/// corner, and nothing else into the frames.
#[test]
fn a_caption_is_written_into_the_frames() {
    let first_frame = |caption| {
        let (_, file) = record(ClipSpec {
            from_secs: 1.0,
            to_secs: 1.1,
            caption,
            ..ClipSpec::default()
        });
        image::load_from_memory(&file).unwrap().to_rgba8()
    };
    let (with, without) = (first_frame(true), first_frame(false));
    assert_eq!(with.dimensions(), without.dimensions());
    let differs: Vec<(u32, u32)> = with
        .enumerate_pixels()
        .filter(|(x, y, p)| without.get_pixel(*x, *y) != *p)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(
        differs.len() > 500,
        "the caption is drawn: {} pixels",
        differs.len()
    );
    assert!(
        differs.iter().all(|&(x, y)| x < 420 && y < 40),
        "only in the top-left corner"
    );
}
