//! Video in the browser: the page's WebCodecs `VideoEncoder` (where the browser offers one)
//! encodes the frames; its H.264 chunks (Annex B) go into an MP4, its VP9 or VP8 chunks
//! into a WebM, both written here as on the desktop.

use std::cell::RefCell;

use anyhow::{Context, bail};
use wasm_bindgen::prelude::*;

use super::mp4::Mp4;
use super::webm::Webm;
use super::{Apng, ClipFormat, FrameEncoder, Stream};

#[wasm_bindgen(inline_js = r#"
const CODECS = [["mp4", "avc1.42001f", true], ["vp9", "vp09.00.41.08", false], ["vp8", "vp8", false]];
export function probeVideo(done) {
  if (typeof VideoEncoder === "undefined") { done(""); return; }
  Promise.all(CODECS.map(([name, codec, annexb]) => {
    const config = { codec, width: 640, height: 480, bitrate: 1e6, framerate: 30 };
    if (annexb) config.avc = { format: "annexb" };
    return VideoEncoder.isConfigSupported(config).then((s) => (s.supported ? name : null), () => null);
  })).then((names) => done(names.filter(Boolean).join(",")));
}
export class ClipEncoder {
  constructor(codec, width, height, fps, bitrate, annexb) {
    this.chunks = []; this.failed = null; this.flushed = false; this.fps = fps;
    this.encoder = new VideoEncoder({
      output: (chunk) => { const data = new Uint8Array(chunk.byteLength); chunk.copyTo(data); this.chunks.push([data, chunk.type === "key"]); },
      error: (e) => { this.failed = String(e); },
    });
    const config = { codec, width, height, bitrate, framerate: fps, latencyMode: "quality" };
    if (annexb) config.avc = { format: "annexb" };
    this.encoder.configure(config);
  }
  encode(rgba, width, height, index, key) {
    const period = 1e6 / this.fps;
    const frame = new VideoFrame(rgba, { format: "RGBA", codedWidth: width, codedHeight: height,
                                         timestamp: Math.round(index * period), duration: Math.round(period) });
    try { this.encoder.encode(frame, { keyFrame: key }); } finally { frame.close(); }
  }
  backlog() { return this.encoder.encodeQueueSize; }
  flush() { this.encoder.flush().then(() => { this.flushed = true; }, (e) => { this.failed = String(e); }); }
  done() { return this.flushed; }
  failure() { return this.failed; }
  nextKey() { return this.chunks.length ? this.chunks[0][1] : undefined; }
  takeChunk() { return this.chunks.shift()[0]; }
  close() { if (this.encoder.state !== "closed") this.encoder.close(); }
}
"#)]
extern "C" {
    #[wasm_bindgen(js_name = probeVideo)]
    fn probe_video(done: &JsValue);

    type ClipEncoder;
    #[wasm_bindgen(constructor, catch)]
    fn new(
        codec: &str,
        width: u32,
        height: u32,
        fps: u32,
        bit_rate: u32,
        annex_b: bool,
    ) -> Result<ClipEncoder, JsValue>;
    #[wasm_bindgen(method, catch)]
    fn encode(
        this: &ClipEncoder,
        rgba: &[u8],
        width: u32,
        height: u32,
        index: u32,
        key: bool,
    ) -> Result<(), JsValue>;
    #[wasm_bindgen(method)]
    fn backlog(this: &ClipEncoder) -> u32;
    #[wasm_bindgen(method)]
    fn flush(this: &ClipEncoder);
    #[wasm_bindgen(method)]
    fn done(this: &ClipEncoder) -> bool;
    #[wasm_bindgen(method)]
    fn failure(this: &ClipEncoder) -> Option<String>;
    #[wasm_bindgen(method, js_name = nextKey)]
    fn next_key(this: &ClipEncoder) -> Option<bool>;
    #[wasm_bindgen(method, js_name = takeChunk)]
    fn take_chunk(this: &ClipEncoder) -> js_sys::Uint8Array;
    #[wasm_bindgen(method)]
    fn close(this: &ClipEncoder);
}

/// What the page's WebCodecs offers: not asked yet, being asked, or the answer.
enum Probe {
    Unasked,
    Asking,
    Answered(Vec<ClipFormat>),
}

thread_local! {
    static PROBE: RefCell<Probe> = const { RefCell::new(Probe::Unasked) };
}

/// The video formats the browser's WebCodecs encodes, once it has said.
fn answered() -> Option<Vec<ClipFormat>> {
    let ask = PROBE.with_borrow_mut(|probe| {
        let unasked = matches!(probe, Probe::Unasked);
        if unasked {
            *probe = Probe::Asking;
        }
        unasked
    });
    if ask {
        // Without WebCodecs the answer comes at once, inside this call.
        let done = Closure::once_into_js(|names: String| {
            let formats = names
                .split(',')
                .filter_map(|n| match n {
                    "mp4" => Some(ClipFormat::Mp4),
                    "vp9" => Some(ClipFormat::WebmVp9),
                    "vp8" => Some(ClipFormat::WebmVp8),
                    _ => None,
                })
                .collect();
            PROBE.set(Probe::Answered(formats));
        });
        probe_video(&done);
    }
    PROBE.with_borrow(|probe| match probe {
        Probe::Answered(formats) => Some(formats.clone()),
        Probe::Unasked | Probe::Asking => None,
    })
}

/// The formats a clip can be written in here, the best first; the animated PNG is last.
pub fn offered() -> Vec<ClipFormat> {
    let mut formats = answered().unwrap_or_default();
    formats.push(ClipFormat::Apng);
    formats
}

/// What the clip form says of the formats offered here.
pub fn offered_note() -> String {
    match answered() {
        None => "Asking this browser which video encoders it offers…".into(),
        Some(formats) if formats.is_empty() => {
            "This browser offers no video encoder (WebCodecs): clips are animated PNGs (lossless, large).".into()
        }
        Some(formats) => format!(
            "This browser's WebCodecs encodes {}; animated PNG is the lossless fallback.",
            super::labels(&formats)
        ),
    }
}

/// The encoder of a clip in `format`.
pub fn encoder(format: ClipFormat, stream: Stream) -> anyhow::Result<Box<dyn FrameEncoder>> {
    if format == ClipFormat::Apng {
        return Ok(Box::new(Apng::new(stream)?));
    }
    if !offered().contains(&format) {
        bail!("{} is not offered by this browser", format.label());
    }
    Ok(Box::new(WebCodecs::new(format, stream)?))
}

/// The file the chunks go into.
enum Container {
    Mp4(Mp4),
    Webm(Webm),
}

/// A clip encoded by the browser's `VideoEncoder`.
struct WebCodecs {
    stream: Stream,
    encoder: ClipEncoder,
    container: Option<Container>,
    /// Frames given so far.
    given: u32,
    flushing: bool,
}

impl WebCodecs {
    fn new(format: ClipFormat, stream: Stream) -> anyhow::Result<Self> {
        let [w, h] = stream.size;
        let (codec, container) = match format {
            ClipFormat::Mp4 => (
                h264_codec(stream.size)?,
                Container::Mp4(Mp4::new(stream.size, stream.fps)?),
            ),
            ClipFormat::WebmVp9 => (
                "vp09.00.41.08".into(),
                Container::Webm(Webm::new("V_VP9", stream.size, stream.fps)?),
            ),
            ClipFormat::WebmVp8 => (
                "vp8".into(),
                Container::Webm(Webm::new("V_VP8", stream.size, stream.fps)?),
            ),
            ClipFormat::Apng => bail!("an animated PNG is not a video"),
        };
        let encoder = ClipEncoder::new(
            &codec,
            w as u32,
            h as u32,
            stream.fps,
            stream.bit_rate(),
            format == ClipFormat::Mp4,
        )
        .map_err(|e| anyhow::anyhow!("the browser's video encoder did not start: {e:?}"))?;
        Ok(Self {
            stream,
            encoder,
            container: Some(container),
            given: 0,
            flushing: false,
        })
    }

    /// Moves the chunks encoded so far into the file.
    fn drain(&mut self) -> anyhow::Result<()> {
        if let Some(e) = self.encoder.failure() {
            bail!("the browser's video encoder failed: {e}");
        }
        let container = self.container.as_mut().context("the clip is finished")?;
        while let Some(key) = self.encoder.next_key() {
            let chunk = self.encoder.take_chunk().to_vec();
            match container {
                Container::Mp4(mp4) => mp4.push_annex_b(&chunk)?,
                Container::Webm(webm) => webm.push(chunk, key),
            }
        }
        Ok(())
    }
}

/// The H.264 codec string: constrained baseline at the lowest level whose frame size (in
/// 16×16 macroblocks, ISO/IEC 14496-10 table A-1) holds the picture.
fn h264_codec([w, h]: [usize; 2]) -> anyhow::Result<String> {
    let macroblocks = w.div_ceil(16) * h.div_ceil(16);
    let level = [
        (1_620, 0x1e),
        (3_600, 0x1f),
        (8_192, 0x28),
        (22_080, 0x32),
        (36_864, 0x33),
    ]
    .iter()
    .find(|(most, _)| macroblocks <= *most)
    .map(|(_, level)| *level)
    .with_context(|| format!("a picture of {w}×{h} pixels is too large for H.264"))?;
    Ok(format!("avc1.42e0{level:02x}"))
}

impl FrameEncoder for WebCodecs {
    fn add(&mut self, rgba: &[u8]) -> anyhow::Result<()> {
        let [w, h] = self.stream.size;
        self.encoder
            .encode(
                rgba,
                w as u32,
                h as u32,
                self.given,
                self.stream.is_key(self.given),
            )
            .map_err(|e| {
                anyhow::anyhow!(
                    "the browser's video encoder refused frame {}: {e:?}",
                    self.given
                )
            })?;
        self.given += 1;
        self.drain()
    }

    fn backlog(&self) -> u32 {
        self.encoder.backlog()
    }

    fn finish(&mut self) -> anyhow::Result<Option<Vec<u8>>> {
        if !self.flushing {
            self.encoder.flush();
            self.flushing = true;
        }
        self.drain()?;
        if !self.encoder.done() {
            return Ok(None);
        }
        self.drain()?;
        let file = match self.container.take().context("the clip is finished")? {
            Container::Mp4(mp4) => mp4.finish()?,
            Container::Webm(webm) => webm.finish()?,
        };
        Ok(Some(file))
    }
}

impl Drop for WebCodecs {
    fn drop(&mut self) {
        self.encoder.close();
    }
}
