//! Clip files: the formats a clip can be written in and their encoders. Every encoder takes
//! the clip's frames one by one (RGBA, all of one size) and gives the file at the end.
//!
//! - MP4 (H.264): natively through OpenH264 (the `openh264` crate, built from its source),
//!   in the browser through WebCodecs where the browser offers an H.264 encoder.
//! - WebM (VP9 or VP8): in the browser through WebCodecs.
//! - Animated PNG: everywhere, lossless and large; the fallback.

#[cfg(not(target_arch = "wasm32"))]
mod h264;
pub mod mp4;
#[cfg(target_arch = "wasm32")]
pub mod webcodecs;
pub mod webm;

use std::io::Write;
use std::sync::{Arc, Mutex};

use anyhow::Context;

#[cfg(not(target_arch = "wasm32"))]
pub use self::h264::H264;

/// A clip's file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ClipFormat {
    /// H.264 in MP4: plays in every browser, player and slide program.
    Mp4,
    /// VP9 in WebM.
    WebmVp9,
    /// VP8 in WebM.
    WebmVp8,
    /// Animated PNG: lossless, every frame whole; large.
    Apng,
}

impl ClipFormat {
    /// Every format, the best first.
    pub const ALL: [Self; 4] = [Self::Mp4, Self::WebmVp9, Self::WebmVp8, Self::Apng];

    /// Its name in the clip form.
    pub fn label(self) -> &'static str {
        match self {
            Self::Mp4 => "MP4 (H.264)",
            Self::WebmVp9 => "WebM (VP9)",
            Self::WebmVp8 => "WebM (VP8)",
            Self::Apng => "animated PNG",
        }
    }

    /// The file name's extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Mp4 => "mp4",
            Self::WebmVp9 | Self::WebmVp8 => "webm",
            Self::Apng => "png",
        }
    }

    /// The file's media type.
    pub fn mime(self) -> &'static str {
        match self {
            Self::Mp4 => "video/mp4",
            Self::WebmVp9 | Self::WebmVp8 => "video/webm",
            Self::Apng => "image/apng",
        }
    }

    /// A video codec's frames are in 4:2:0 chroma: its picture has even sides.
    pub fn even_sides(self) -> bool {
        self != Self::Apng
    }
}

/// The formats' names, as a list.
pub fn labels(formats: &[ClipFormat]) -> String {
    formats
        .iter()
        .map(|f| f.label())
        .collect::<Vec<_>>()
        .join(", ")
}

/// An encoder of one clip's frames.
pub trait FrameEncoder {
    /// Adds the next frame: RGBA rows of the clip's size.
    fn add(&mut self, rgba: &[u8]) -> anyhow::Result<()>;
    /// Frames given that are still being encoded (the recording waits while there are many).
    fn backlog(&self) -> u32 {
        0
    }
    /// After the last frame: the file once every frame is encoded, `None` while they are not.
    fn finish(&mut self) -> anyhow::Result<Option<Vec<u8>>>;
}

/// The clip's frames and what to make of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stream {
    /// Pixels, width and height.
    pub size: [usize; 2],
    /// Frames per second.
    pub fps: u32,
    /// Frames in the clip.
    pub frames: u32,
}

impl Stream {
    /// The bit rate asked of a video encoder: 0.15 bit a pixel, at most 1.5 Mbit/s, so that
    /// 20 s of any clip is asked for at most 3.75 MB (encoders overshoot by some 25 %: 5 MB
    /// is the most a 20 s clip should take).
    pub fn bit_rate(&self) -> u32 {
        let per_second = (self.size[0] * self.size[1]) as f64 * f64::from(self.fps) * 0.15;
        per_second.clamp(200_000.0, 1_500_000.0) as u32
    }

    /// A key frame every 2 s, and first.
    pub fn is_key(&self, index: u32) -> bool {
        index.is_multiple_of(2 * self.fps)
    }
}

/// The lossless fallback: an animated PNG.
pub struct Apng {
    bytes: Bytes,
    writer: Option<png::Writer<Bytes>>,
}

impl Apng {
    pub fn new(stream: Stream) -> anyhow::Result<Self> {
        let bytes = Bytes::default();
        let [w, h] = stream.size;
        let mut encoder = png::Encoder::new(bytes.clone(), u32::try_from(w)?, u32::try_from(h)?);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_animated(stream.frames, 0)?;
        encoder.set_frame_delay(1, u16::try_from(stream.fps).unwrap_or(30))?;
        Ok(Self {
            writer: Some(encoder.write_header()?),
            bytes,
        })
    }
}

impl FrameEncoder for Apng {
    fn add(&mut self, rgba: &[u8]) -> anyhow::Result<()> {
        let writer = self.writer.as_mut().context("the clip is finished")?;
        writer
            .write_image_data(rgba)
            .context("cannot encode the clip's frame")
    }

    fn finish(&mut self) -> anyhow::Result<Option<Vec<u8>>> {
        if let Some(writer) = self.writer.take() {
            writer.finish().context("cannot finish the clip")?;
        }
        let bytes = self
            .bytes
            .0
            .lock()
            .map(|mut b| std::mem::take(&mut *b))
            .map_err(|_| anyhow::anyhow!("clip buffer poisoned"))?;
        Ok(Some(bytes))
    }
}

/// The encoded bytes, shared with the PNG writer while it writes.
#[derive(Clone, Default)]
struct Bytes(Arc<Mutex<Vec<u8>>>);

impl Write for Bytes {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        self.0
            .lock()
            .map_err(|_| std::io::Error::other("clip buffer poisoned"))?
            .extend_from_slice(data);
        Ok(data.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The formats a clip can be written in here, the best first; the animated PNG is last.
#[cfg(not(target_arch = "wasm32"))]
pub fn offered() -> Vec<ClipFormat> {
    vec![ClipFormat::Mp4, ClipFormat::Apng]
}

/// What the clip form says of the formats offered here.
#[cfg(not(target_arch = "wasm32"))]
pub fn offered_note() -> String {
    "Formats here: MP4 (H.264, through OpenH264) or animated PNG (lossless, tens of times larger)."
        .into()
}

/// The encoder of a clip in `format`.
#[cfg(not(target_arch = "wasm32"))]
pub fn encoder(format: ClipFormat, stream: Stream) -> anyhow::Result<Box<dyn FrameEncoder>> {
    match format {
        ClipFormat::Apng => Ok(Box::new(Apng::new(stream)?)),
        ClipFormat::Mp4 => Ok(Box::new(H264::new(stream)?)),
        other => anyhow::bail!(
            "{} is not offered on the desktop: MP4 (H.264) or animated PNG",
            other.label()
        ),
    }
}

#[cfg(target_arch = "wasm32")]
pub use webcodecs::{encoder, offered, offered_note};

#[cfg(test)]
mod tests {
    use super::webm::Webm;
    use super::*;

    /// A moving gradient: frame `i` of `size`.
    fn frame([w, h]: [usize; 2], i: usize) -> Vec<u8> {
        (0..w * h)
            .flat_map(|p| {
                let (x, y) = (p % w, p / w);
                [((x + 2 * i) * 4) as u8, (y * 5) as u8, 128, 255]
            })
            .collect()
    }

    #[test]
    fn h264_clips_are_mp4_files_a_reader_and_a_decoder_take() {
        let stream = Stream {
            size: [96, 64],
            fps: 30,
            frames: 75,
        };
        let mut encoder = encoder(ClipFormat::Mp4, stream).unwrap();
        let frames: Vec<Vec<u8>> = (0..75).map(|i| frame(stream.size, i)).collect();
        for f in &frames {
            encoder.add(f).unwrap();
        }
        let file = encoder.finish().unwrap().expect("synchronous");
        let size = file.len() as u64;
        let mut reader = ::mp4::Mp4Reader::read_header(std::io::Cursor::new(file), size).unwrap();
        assert_eq!(reader.duration(), std::time::Duration::from_millis(2500));
        let track = &reader.tracks()[&1];
        assert_eq!((track.width(), track.height()), (96, 64));
        assert_eq!(track.media_type().unwrap(), ::mp4::MediaType::H264);
        let sets = [
            track.sequence_parameter_set().unwrap().to_vec(),
            track.picture_parameter_set().unwrap().to_vec(),
        ];
        assert_eq!(
            reader.sample_count(1).unwrap(),
            75,
            "every frame, none dropped"
        );
        let mut decoder = ::openh264::decoder::Decoder::new().unwrap();
        let mut keys = Vec::new();
        for n in 1..=75u32 {
            let sample = reader.read_sample(1, n).unwrap().unwrap();
            if sample.is_sync {
                keys.push(n);
            }
            assert_eq!(sample.start_time, u64::from(n - 1), "one frame period each");
            // The reader gives length-prefixed units; the decoder takes Annex B.
            let mut annex_b = Vec::new();
            if n == 1 {
                for set in &sets {
                    annex_b.extend_from_slice(&[0, 0, 0, 1]);
                    annex_b.extend_from_slice(set);
                }
            }
            let mut units = &sample.bytes[..];
            while units.len() > 4 {
                let len = u32::from_be_bytes([units[0], units[1], units[2], units[3]]) as usize;
                annex_b.extend_from_slice(&[0, 0, 0, 1]);
                annex_b.extend_from_slice(&units[4..4 + len]);
                units = &units[4 + len..];
            }
            let picture = decoder
                .decode(&annex_b)
                .unwrap()
                .expect("a picture per sample");
            let mut rgb = vec![0; 96 * 64 * 3];
            picture.write_rgb8(&mut rgb);
            let source = &frames[n as usize - 1];
            let error: f64 = rgb
                .chunks(3)
                .zip(source.chunks(4))
                .map(|(d, s)| {
                    (0..3)
                        .map(|c| (f64::from(d[c]) - f64::from(s[c])).abs())
                        .sum::<f64>()
                        / 3.0
                })
                .sum::<f64>()
                / (96.0 * 64.0);
            assert!(
                error < 12.0,
                "frame {n} decodes to what was drawn: mean error {error:.1} of 255"
            );
        }
        assert_eq!(keys, [1, 61], "a key frame every 2 s");
    }

    #[test]
    fn webm_files_are_read_back_frame_for_frame() {
        use matroska_demuxer::{Frame, MatroskaFile};
        let mut webm = Webm::new("V_VP9", [536, 316], 30).unwrap();
        for i in 0..1000u32 {
            webm.push(i.to_le_bytes().repeat(3), i.is_multiple_of(60));
        }
        let file = webm.finish().unwrap();
        let mut mkv = MatroskaFile::open(std::io::Cursor::new(file)).unwrap();
        assert_eq!(mkv.info().duration(), Some(1000.0 * 1000.0 / 30.0));
        let track = &mkv.tracks()[0];
        assert_eq!(track.codec_id(), "V_VP9");
        let video = track.video().unwrap();
        assert_eq!(
            (video.pixel_width().get(), video.pixel_height().get()),
            (536, 316)
        );
        let mut frame = Frame::default();
        let mut i = 0u32;
        while mkv.next_frame(&mut frame).unwrap() {
            assert_eq!(frame.data, i.to_le_bytes().repeat(3));
            assert_eq!(
                frame.timestamp,
                (u64::from(i) * 1000 + 15) / 30,
                "frame {i}"
            );
            assert_eq!(frame.is_keyframe, Some(i.is_multiple_of(60)));
            i += 1;
        }
        assert_eq!(i, 1000, "every frame, across clusters of at most 30 s");
        assert!(Webm::new("V_VP8", [0, 10], 30).is_err());
        assert!(
            Webm::new("V_VP8", [10, 10], 30).unwrap().finish().is_err(),
            "no key frame"
        );
    }

    #[test]
    fn bit_rates_keep_twenty_seconds_under_five_megabytes() {
        for size in [[64, 48], [536, 316], [1280, 800], [3840, 2160]] {
            let rate = Stream {
                size,
                fps: 60,
                frames: 1,
            }
            .bit_rate();
            assert!(
                f64::from(rate) * 20.0 / 8.0 * 1.25 <= 5e6,
                "{size:?}: {rate}"
            );
        }
    }
}
