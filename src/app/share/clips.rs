//! Clips of the recorded run: the 3D view or the whole window between two instants of the
//! timeline at a fixed frame rate, as a video or an animated PNG ([`super::video`]).
//! Frame-accurate: each frame is the window drawn at its own instant of the history (the view
//! time is set, the frame drawn and its capture asked for, while up to [`MAX_IN_FLIGHT`]
//! earlier captures are still on their way), so a slow machine gives the same clip, only
//! later.

use std::sync::{Arc, Mutex};

use anyhow::{Context, bail};

use super::video::{ClipFormat, FrameEncoder, Stream};
use crate::app::platform::marks;
use crate::app::session::Session;

/// Most frames in a clip.
pub const MAX_FRAMES: u32 = 1800;
/// Allowed frame rates, frames per second.
pub const FPS_RANGE: std::ops::RangeInclusive<u32> = 1..=60;

/// What a clip shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Framing {
    /// The 3D view only.
    View3d,
    /// The whole window.
    Window,
}

/// The clip asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipSpec {
    /// First instant, s.
    pub from_secs: f64,
    /// Last instant (excluded), s.
    pub to_secs: f64,
    /// Frames per second.
    pub fps: u32,
    /// The 3D view or the whole window.
    pub framing: Framing,
    /// The file's format.
    pub format: ClipFormat,
    /// The time, the scenario's name and the tracking error written on the 3D view.
    pub caption: bool,
}

impl Default for ClipSpec {
    fn default() -> Self {
        Self {
            from_secs: 0.0,
            to_secs: 2.0,
            fps: 30,
            framing: Framing::View3d,
            format: ClipFormat::Apng,
            caption: true,
        }
    }
}

impl ClipSpec {
    /// Frames in the clip.
    pub fn frames(&self) -> u32 {
        ((self.to_secs - self.from_secs) * f64::from(self.fps)).round() as u32
    }

    /// Checks the spec against a history that ends at `latest_secs`.
    pub fn check(&self, latest_secs: f64) -> anyhow::Result<()> {
        let (from, to) = (self.from_secs, self.to_secs);
        if !(from.is_finite() && from >= 0.0) {
            bail!("clip from = {from} s is not allowed: a time of the recorded run, 0 or more");
        }
        if !(to.is_finite() && to > from && to <= latest_secs + 1e-9) {
            bail!(
                "clip to = {to} s is not allowed: after from = {from} s and at most the latest recorded time {latest_secs:.3} s"
            );
        }
        if !FPS_RANGE.contains(&self.fps) {
            bail!(
                "clip frame rate = {} is not allowed: {}–{} frames per second",
                self.fps,
                FPS_RANGE.start(),
                FPS_RANGE.end()
            );
        }
        let frames = self.frames();
        if !(1..=MAX_FRAMES).contains(&frames) {
            bail!(
                "a clip of {frames} frames is not allowed: 1–{MAX_FRAMES} (shorten it or lower the frame rate)"
            );
        }
        Ok(())
    }
}

/// Frames a video encoder may have in hand before the recording waits for it.
const MAX_BACKLOG: u32 = 8;
/// Frames drawn whose captures may be on their way at once (a capture arrives some frames
/// after its own: the next instants are drawn meanwhile).
const MAX_IN_FLIGHT: u32 = 4;

/// Captures of a clip's frames as they arrive, with their frame numbers.
type Arrivals = Arc<Mutex<Vec<(u32, Arc<egui::ColorImage>)>>>;

/// A clip being recorded: one frame per drawn frame of the app.
pub struct Recording {
    spec: ClipSpec,
    frames: u32,
    /// Frames drawn at their instants and asked to be captured so far.
    drawn: u32,
    /// Frames captured and encoded so far.
    done: u32,
    /// Where this recording's captures arrive.
    arrivals: Arrivals,
    encoder: Option<Box<dyn FrameEncoder>>,
    /// Size of every frame, pixels (the first frame's).
    size: Option<[usize; 2]>,
    /// Frames still to draw before the first capture, so the layout has settled (the
    /// progress bar appears, the view moves to the past).
    settling: u8,
}

impl Recording {
    /// Starts recording `spec` from a history that ends at `latest_secs`, in one of the
    /// `offered` formats.
    pub fn start(spec: ClipSpec, latest_secs: f64, offered: &[ClipFormat]) -> anyhow::Result<Self> {
        spec.check(latest_secs)?;
        if !offered.contains(&spec.format) {
            bail!(
                "clip format {} is not offered here: {}",
                spec.format.label(),
                super::video::labels(offered)
            );
        }
        Ok(Self {
            frames: spec.frames(),
            spec,
            drawn: 0,
            done: 0,
            arrivals: Arrivals::default(),
            encoder: None,
            size: None,
            settling: 2,
        })
    }

    /// The clip's spec.
    pub fn spec(&self) -> &ClipSpec {
        &self.spec
    }

    /// Share of the frames captured, 0–1.
    pub fn fraction(&self) -> f64 {
        f64::from(self.done) / f64::from(self.frames.max(1))
    }

    /// The instant of the frame to draw now, when one is due (none while too many captures
    /// are on their way or the encoder is behind).
    pub fn due(&self) -> Option<f64> {
        let behind = self
            .encoder
            .as_ref()
            .is_some_and(|e| e.backlog() > MAX_BACKLOG);
        let waiting = self.drawn - self.done >= MAX_IN_FLIGHT;
        (!waiting && !behind && self.drawn < self.frames)
            .then(|| self.spec.from_secs + f64::from(self.drawn) / f64::from(self.spec.fps))
    }

    /// Notes that the frame due was drawn; the number of the frame to capture, if it is one.
    pub fn drawn(&mut self) -> Option<u32> {
        self.due()?;
        if self.settling > 0 {
            self.settling -= 1;
            return None;
        }
        self.drawn += 1;
        Some(self.drawn - 1)
    }

    /// The captures arrived since the last call, in frame order; an error when one is
    /// missing from the order.
    fn arrived(&self) -> anyhow::Result<Vec<Arc<egui::ColorImage>>> {
        let mut arrived = self
            .arrivals
            .lock()
            .map(|mut a| std::mem::take(&mut *a))
            .map_err(|_| anyhow::anyhow!("clip captures poisoned"))?;
        arrived.sort_by_key(|(n, _)| *n);
        for ((n, _), next) in arrived.iter().zip(self.done..) {
            if *n != next {
                bail!("frame {next} of the clip was not captured: record again");
            }
        }
        Ok(arrived.into_iter().map(|(_, image)| image).collect())
    }

    /// Adds the captured window `image`, cropped to `crop` (pixels) for the 3D view; the
    /// first frame starts the encoder.
    pub fn add(
        &mut self,
        image: &egui::ColorImage,
        crop: Option<egui::Rect>,
    ) -> anyhow::Result<()> {
        let (pixels, size) = cropped(image, crop, self.spec.format.even_sides())?;
        match self.size {
            None => {
                let stream = Stream {
                    size,
                    fps: self.spec.fps,
                    frames: self.frames,
                };
                self.encoder = Some(super::video::encoder(self.spec.format, stream)?);
                self.size = Some(size);
            }
            Some(first) if first != size => bail!(
                "the window changed size during the recording ({}×{} to {}×{} pixels): record again",
                first[0],
                first[1],
                size[0],
                size[1]
            ),
            Some(_) => {}
        }
        self.encoder
            .as_mut()
            .context("the clip has no encoder")?
            .add(&pixels)?;
        self.done += 1;
        Ok(())
    }

    /// The finished file, once every frame is captured and encoded.
    pub fn file(&mut self) -> anyhow::Result<Option<Vec<u8>>> {
        match &mut self.encoder {
            Some(encoder) if self.done == self.frames => encoder.finish(),
            _ => Ok(None),
        }
    }

    /// Every frame is captured: the encoder is finishing the file.
    pub fn encoding(&self) -> bool {
        self.done == self.frames
    }
}

/// The RGBA bytes of `image` inside `crop` (all of it without), and their size.
/// With `even`, the last column or row is left out of an odd side.
fn cropped(
    image: &egui::ColorImage,
    crop: Option<egui::Rect>,
    even: bool,
) -> anyhow::Result<(Vec<u8>, [usize; 2])> {
    let [w, h] = image.size;
    let full = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w as f32, h as f32));
    let rect = crop.map_or(full, |c| c.intersect(full));
    let (x0, y0) = (rect.min.x.round() as usize, rect.min.y.round() as usize);
    let (x1, y1) = (
        (rect.max.x.round() as usize).min(w),
        (rect.max.y.round() as usize).min(h),
    );
    let (x1, y1) = if even {
        (
            x1 - (x1.saturating_sub(x0)) % 2,
            y1 - (y1.saturating_sub(y0)) % 2,
        )
    } else {
        (x1, y1)
    };
    if x1 <= x0 || y1 <= y0 {
        bail!("the 3D view is not on screen: nothing to record");
    }
    let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0) * 4);
    for y in y0..y1 {
        for c in &image.pixels[y * w + x0..y * w + x1] {
            pixels.extend_from_slice(&c.to_array());
        }
    }
    Ok((pixels, [x1 - x0, y1 - y0]))
}

/// A screenshot captured after it was drawn (eframe fills it a frame or two later).
type Slot = Arc<Mutex<Option<Arc<egui::ColorImage>>>>;

/// Captures of the window: screenshots, and clips of the history with their form.
#[derive(Default)]
pub struct Capture {
    /// The clip form under the timeline.
    pub form: ClipForm,
    /// The clip being recorded.
    recording: Option<Recording>,
    /// Where a requested screenshot arrives.
    screenshot: Slot,
}

/// What a clip gave this frame.
pub enum ClipDone {
    /// The finished clip, in this format.
    Saved(ClipFormat, Vec<u8>),
    /// The clip stopped with this error.
    Failed(anyhow::Error),
}

impl Capture {
    /// Asks for a PNG of the window as drawn this frame ([`Capture::take_screenshot`]).
    pub fn request_screenshot(&self, ctx: &egui::Context) {
        capture_into(ctx, &self.screenshot);
    }

    /// The screenshot asked for, once it has arrived.
    pub fn take_screenshot(&self) -> Option<Arc<egui::ColorImage>> {
        self.screenshot.lock().ok().and_then(|mut s| s.take())
    }

    /// The clip being recorded, if any.
    pub fn recording(&self) -> Option<&Recording> {
        self.recording.as_ref()
    }

    /// Starts recording `spec` (checked against the history up to `latest_secs`).
    pub fn start(&mut self, spec: ClipSpec, latest_secs: f64) -> anyhow::Result<()> {
        self.recording = Some(Recording::start(
            spec,
            latest_secs,
            &super::video::offered(),
        )?);
        Ok(())
    }

    /// Before the frame is drawn: takes a captured clip frame in (cropped to `view3d`, in
    /// points, when the clip frames the 3D view), and shows the instant of the next frame due
    /// by pausing `session` there. The finished clip, or why it stopped.
    pub fn poll(
        &mut self,
        ctx: &egui::Context,
        view3d: egui::Rect,
        session: &mut Session,
    ) -> Option<ClipDone> {
        let clip = self.recording.as_mut()?;
        ctx.request_repaint();
        let ppp = ctx.pixels_per_point();
        let crop = (clip.spec().framing == Framing::View3d).then(|| {
            egui::Rect::from_min_max(
                (view3d.min.to_vec2() * ppp).to_pos2(),
                (view3d.max.to_vec2() * ppp).to_pos2(),
            )
        });
        let added = clip
            .arrived()
            .and_then(|images| images.iter().try_for_each(|image| clip.add(image, crop)));
        match added.and_then(|()| clip.file()) {
            Ok(None) => {}
            Ok(Some(file)) => {
                let format = clip.spec().format;
                self.recording = None;
                return Some(ClipDone::Saved(format, file));
            }
            Err(e) => {
                self.recording = None;
                return Some(ClipDone::Failed(e));
            }
        }
        if let Some(t) = clip.due() {
            session.set_playing(false);
            session.seek(t);
        }
        None
    }

    /// After the frame is drawn: captures it when it was a clip's frame.
    pub fn frame_drawn(&mut self, ctx: &egui::Context) {
        let Some(clip) = self.recording.as_mut() else {
            return;
        };
        if let Some(n) = clip.drawn() {
            let arrivals = Arc::clone(&clip.arrivals);
            ctx.request_screenshot(move |image| {
                if let Ok(mut arrivals) = arrivals.lock() {
                    arrivals.push((n, image));
                }
            });
        }
    }

    /// The clip form, or the running recording's progress and Cancel, under the timeline.
    pub fn ui(&mut self, ui: &mut egui::Ui, latest_secs: f64) {
        if let Some(clip) = self.form.ui(ui, latest_secs, &mut self.recording) {
            self.recording = Some(clip);
        }
    }
}

/// The clip's caption in the top-left corner of the 3D view (`view`): the instant shown, the
/// scenario's name and the tracking error then.
pub fn caption_ui(ui: &egui::Ui, view: egui::Rect, session: &Session) {
    let run = session.active();
    let Some(record) = session.simulation().records().get(session.shown_index(run)) else {
        return;
    };
    let name = session.preset_name().unwrap_or("custom scenario");
    let error = record.error.norm();
    let error = match error {
        e if e < 1e-3 => format!("{:.1} µm", e * 1e6),
        e if e < 1.0 => format!("{:.1} mm", e * 1e3),
        e => format!("{e:.2} m"),
    };
    let text = format!(
        "t = {:.2} s  ·  {name}  ·  tracking error {error}",
        record.t_secs
    );
    let painter = ui.painter_at(view);
    let font = egui::FontId::proportional(14.0);
    let galley = painter.layout_no_wrap(text, font, egui::Color32::WHITE);
    let at = view.left_top() + egui::vec2(8.0, 8.0);
    let back = egui::Rect::from_min_size(at, galley.size()).expand(4.0);
    painter.rect_filled(back, 4.0, egui::Color32::from_black_alpha(160));
    painter.galley(at, galley, egui::Color32::WHITE);
}

/// Asks for a capture of the window as drawn this frame, into `slot`.
fn capture_into(ctx: &egui::Context, slot: &Slot) {
    let slot = Arc::clone(slot);
    ctx.request_screenshot(move |image| {
        if let Ok(mut slot) = slot.lock() {
            *slot = Some(image);
        }
    });
}

/// The clip form under the timeline: the span, the frame rate, the framing, the format and
/// the caption, and the recording's progress.
#[derive(Default)]
pub struct ClipForm {
    /// Shown.
    pub open: bool,
    /// The clip asked for.
    pub spec: ClipSpec,
    /// The user picked the format (else the best one offered is taken).
    pub format_chosen: bool,
    /// Why the last start was refused.
    pub error: Option<String>,
}

impl ClipForm {
    /// The form, or the running recording's progress and Cancel. Returns a recording to
    /// start.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        latest_secs: f64,
        recording: &mut Option<Recording>,
    ) -> Option<Recording> {
        for name in ["clipTo", "clipFormat", "clipVp9", "clipVp8", "clipRecord"] {
            marks::mark(ui.ctx(), name, egui::Rect::NOTHING);
        }
        if let Some(clip) = recording {
            let mut cancel = false;
            ui.horizontal(|ui| {
                let text = if clip.encoding() {
                    format!("encoding the {}", clip.spec.format.label())
                } else {
                    format!("recording: frame {} of {}", clip.done, clip.frames)
                };
                ui.add(
                    egui::ProgressBar::new(clip.fraction() as f32)
                        .text(text)
                        .desired_width(300.0),
                );
                cancel = ui.button("Cancel").clicked();
            });
            if cancel {
                *recording = None;
            }
            return None;
        }
        if !self.open {
            return None;
        }
        let offered = super::video::offered();
        if !self.format_chosen || !offered.contains(&self.spec.format) {
            self.spec.format = offered[0];
        }
        let mut start = None;
        ui.horizontal_wrapped(|ui| {
            let spec = &mut self.spec;
            ui.label("clip from");
            ui.add(
                egui::DragValue::new(&mut spec.from_secs)
                    .speed(0.01)
                    .suffix(" s"),
            );
            ui.label("to");
            let to = ui.add(
                egui::DragValue::new(&mut spec.to_secs)
                    .speed(0.01)
                    .suffix(" s"),
            );
            marks::mark(ui.ctx(), "clipTo", to.rect);
            ui.add(
                egui::DragValue::new(&mut spec.fps)
                    .range(FPS_RANGE)
                    .suffix(" fps"),
            );
            ui.selectable_value(&mut spec.framing, Framing::View3d, "3D view");
            ui.selectable_value(&mut spec.framing, Framing::Window, "window");
            let before = spec.format;
            let combo = egui::ComboBox::from_id_salt("clipFormat")
                .selected_text(spec.format.label())
                .show_ui(ui, |ui| {
                    for format in &offered {
                        let entry = ui.selectable_value(&mut spec.format, *format, format.label());
                        match format {
                            ClipFormat::WebmVp9 => marks::mark(ui.ctx(), "clipVp9", entry.rect),
                            ClipFormat::WebmVp8 => marks::mark(ui.ctx(), "clipVp8", entry.rect),
                            ClipFormat::Mp4 | ClipFormat::Apng => {}
                        }
                    }
                });
            marks::mark(ui.ctx(), "clipFormat", combo.response.rect);
            self.format_chosen |= spec.format != before;
            ui.checkbox(&mut spec.caption, "caption").on_hover_text(
                "The time, the scenario and the tracking error written on the 3D view",
            );
            ui.weak(format!("{} frames", spec.frames()));
            let record = ui
                .button("Record")
                .on_hover_text("Each frame drawn at its own instant of the history, then saved");
            marks::mark(ui.ctx(), "clipRecord", record.rect);
            if record.clicked() {
                match Recording::start(*spec, latest_secs, &offered) {
                    Ok(clip) => {
                        self.error = None;
                        start = Some(clip);
                    }
                    Err(e) => self.error = Some(format!("{e:#}")),
                }
            }
        });
        ui.weak(super::video::offered_note());
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        start
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_are_checked_against_the_history() {
        let ok = ClipSpec::default();
        assert!(ok.check(3.0).is_ok());
        assert_eq!(ok.frames(), 60);
        let bad = |spec: ClipSpec, says: &str| {
            let e = format!("{:#}", spec.check(3.0).unwrap_err());
            assert!(e.contains(says), "{e}");
        };
        bad(
            ClipSpec { to_secs: 4.0, ..ok },
            "latest recorded time 3.000 s",
        );
        bad(
            ClipSpec {
                from_secs: f64::NAN,
                ..ok
            },
            "clip from = NaN",
        );
        bad(ClipSpec { to_secs: 0.0, ..ok }, "after from");
        bad(ClipSpec { fps: 0, ..ok }, "frame rate = 0");
        bad(ClipSpec { to_secs: 1e9, ..ok }, "latest");
    }

    #[test]
    fn frames_encode_into_an_apng_a_decoder_reads() {
        use image::AnimationDecoder;
        let spec = ClipSpec {
            from_secs: 0.0,
            to_secs: 0.1,
            framing: Framing::Window,
            ..ClipSpec::default()
        };
        assert!(
            Recording::start(
                ClipSpec {
                    format: ClipFormat::WebmVp9,
                    ..spec
                },
                1.0,
                &[ClipFormat::Apng]
            )
            .is_err_and(|e| e
                .to_string()
                .contains("WebM (VP9) is not offered here: animated PNG"))
        );
        let mut clip = Recording::start(spec, 1.0, &[ClipFormat::Apng]).unwrap();
        assert!(
            clip.drawn().is_none() && clip.drawn().is_none(),
            "two frames to settle"
        );
        let crop = egui::Rect::from_min_size(egui::pos2(2.0, 1.0), egui::vec2(4.0, 3.0));
        assert_eq!(
            [clip.drawn(), clip.drawn()],
            [Some(0), Some(1)],
            "drawn before the captures come"
        );
        for i in 0..2u8 {
            assert!(clip.file().unwrap().is_none());
            let image = egui::ColorImage::new([8, 6], vec![egui::Color32::from_gray(i * 80); 48]);
            clip.add(&image, Some(crop)).unwrap();
        }
        assert_eq!(clip.drawn(), Some(2));
        assert!(clip.due().is_none(), "every frame drawn");
        let image = egui::ColorImage::new([8, 6], vec![egui::Color32::from_gray(160); 48]);
        clip.arrivals.lock().unwrap().push((2, Arc::new(image)));
        for image in clip.arrived().unwrap() {
            clip.add(&image, Some(crop)).unwrap();
        }
        let file = clip.file().unwrap().expect("finished after the last frame");
        let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(file)).unwrap();
        let frames: Vec<_> = decoder
            .apng()
            .unwrap()
            .into_frames()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[2].buffer().dimensions(), (4, 3));
        assert_eq!(frames[2].buffer().get_pixel(0, 0).0, [160, 160, 160, 255]);
    }

    #[test]
    fn captures_are_taken_in_order_and_a_lost_one_is_said() {
        let spec = ClipSpec::default();
        let mut clip = Recording::start(spec, 3.0, &[ClipFormat::Apng]).unwrap();
        while clip.drawn().is_none() {}
        for _ in 1..MAX_IN_FLIGHT {
            assert!(clip.drawn().is_some());
        }
        assert!(
            clip.due().is_none(),
            "at most {MAX_IN_FLIGHT} captures on their way"
        );
        let image = Arc::new(egui::ColorImage::new([2, 2], vec![egui::Color32::RED; 4]));
        clip.arrivals
            .lock()
            .unwrap()
            .extend([(1, Arc::clone(&image)), (0, Arc::clone(&image))]);
        assert_eq!(clip.arrived().unwrap().len(), 2, "sorted into order");
        clip.arrivals.lock().unwrap().push((3, image));
        let e = clip.arrived().unwrap_err().to_string();
        assert!(e.contains("frame 0 of the clip was not captured"), "{e}");
    }

    #[test]
    fn video_frames_have_even_sides() {
        let image = egui::ColorImage::new([9, 7], vec![egui::Color32::WHITE; 63]);
        let crop = egui::Rect::from_min_size(egui::pos2(1.0, 1.0), egui::vec2(5.0, 5.0));
        assert_eq!(cropped(&image, Some(crop), true).unwrap().1, [4, 4]);
        assert_eq!(cropped(&image, Some(crop), false).unwrap().1, [5, 5]);
        assert_eq!(cropped(&image, None, true).unwrap().1, [8, 6]);
    }
}
