//! H.264 on the desktop: OpenH264's encoder (Cisco's, compiled from its source by the
//! `openh264` crate), its Annex B frames put in an MP4.

use anyhow::{Context, bail};
use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, Profile, RateControlMode,
};
use openh264::formats::{RgbaSliceU8, YUVBuffer};

use super::mp4::Mp4;
use super::{FrameEncoder, Stream};

/// A clip encoded to H.264 as its frames come.
pub struct H264 {
    stream: Stream,
    encoder: Encoder,
    mp4: Option<Mp4>,
    /// The frame being encoded, in the encoder's colours (one buffer for the whole clip).
    yuv: YUVBuffer,
    /// Frames encoded so far.
    done: u32,
}

impl H264 {
    pub fn new(stream: Stream) -> anyhow::Result<Self> {
        let [w, h] = stream.size;
        if !w.is_multiple_of(2) || !h.is_multiple_of(2) {
            bail!("H.264 needs even sides, not {w}×{h} pixels");
        }
        let config = EncoderConfig::new()
            .profile(Profile::Baseline)
            .bitrate(BitRate::from_bps(stream.bit_rate()))
            .max_frame_rate(FrameRate::from_hz(stream.fps as f32))
            // Every frame of the history is in the clip: the quality follows the bit budget
            // (OpenH264's buffer-based control), never by dropping frames.
            .rate_control_mode(RateControlMode::Bufferbased)
            .skip_frames(false);
        let encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .context("OpenH264 did not start")?;
        Ok(Self {
            mp4: Some(Mp4::new(stream.size, stream.fps)?),
            yuv: YUVBuffer::new(w, h),
            stream,
            encoder,
            done: 0,
        })
    }
}

impl FrameEncoder for H264 {
    fn add(&mut self, rgba: &[u8]) -> anyhow::Result<()> {
        let mp4 = self.mp4.as_mut().context("the clip is finished")?;
        if self.stream.is_key(self.done) {
            self.encoder.force_intra_frame();
        }
        let [w, h] = self.stream.size;
        if rgba.len() != w * h * 4 {
            bail!("frame {} is not of the clip's {w}×{h} pixels", self.done);
        }
        self.yuv.read_rgba8(RgbaSliceU8::new(rgba, (w, h)));
        let frame = self
            .encoder
            .encode(&self.yuv)
            .with_context(|| format!("OpenH264 could not encode frame {}", self.done))?;
        let bytes = match frame.frame_type() {
            FrameType::Skip | FrameType::Invalid => Vec::new(),
            _ => frame.to_vec(),
        };
        mp4.push_annex_b(&bytes)?;
        self.done += 1;
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<Option<Vec<u8>>> {
        let mp4 = self.mp4.take().context("the clip is finished")?;
        mp4.finish().map(Some)
    }
}
