//! A WebM file (Matroska's subset for the web, EBML elements) of one VP8 or VP9 video track,
//! written whole when the last frame is in: the EBML header, then one Segment with its Info,
//! Tracks, a Cluster from each key frame (SimpleBlocks, millisecond timestamps) and Cues that
//! let a player seek to them.

use anyhow::{Context, bail};

/// Element IDs (the Matroska specification, RFC 9559).
mod id {
    pub const EBML: u32 = 0x1a45_dfa3;
    pub const EBML_VERSION: u32 = 0x4286;
    pub const EBML_READ_VERSION: u32 = 0x42f7;
    pub const EBML_MAX_ID_LENGTH: u32 = 0x42f2;
    pub const EBML_MAX_SIZE_LENGTH: u32 = 0x42f3;
    pub const DOC_TYPE: u32 = 0x4282;
    pub const DOC_TYPE_VERSION: u32 = 0x4287;
    pub const DOC_TYPE_READ_VERSION: u32 = 0x4285;
    pub const SEGMENT: u32 = 0x1853_8067;
    pub const INFO: u32 = 0x1549_a966;
    pub const TIMESTAMP_SCALE: u32 = 0x2a_d7b1;
    pub const DURATION: u32 = 0x4489;
    pub const MUXING_APP: u32 = 0x4d80;
    pub const WRITING_APP: u32 = 0x5741;
    pub const TRACKS: u32 = 0x1654_ae6b;
    pub const TRACK_ENTRY: u32 = 0xae;
    pub const TRACK_NUMBER: u32 = 0xd7;
    pub const TRACK_UID: u32 = 0x73c5;
    pub const TRACK_TYPE: u32 = 0x83;
    pub const FLAG_LACING: u32 = 0x9c;
    pub const DEFAULT_DURATION: u32 = 0x23_e383;
    pub const CODEC_ID: u32 = 0x86;
    pub const VIDEO: u32 = 0xe0;
    pub const PIXEL_WIDTH: u32 = 0xb0;
    pub const PIXEL_HEIGHT: u32 = 0xba;
    pub const CLUSTER: u32 = 0x1f43_b675;
    pub const TIMESTAMP: u32 = 0xe7;
    pub const SIMPLE_BLOCK: u32 = 0xa3;
    pub const CUES: u32 = 0x1c53_bb6b;
    pub const CUE_POINT: u32 = 0xbb;
    pub const CUE_TIME: u32 = 0xb3;
    pub const CUE_TRACK_POSITIONS: u32 = 0xb7;
    pub const CUE_TRACK: u32 = 0xf7;
    pub const CUE_CLUSTER_POSITION: u32 = 0xf1;
}

/// A cluster's block timestamps are 16-bit offsets in ms: a new cluster starts before them.
const CLUSTER_SPAN_MS: u64 = 30_000;

/// A WebM being written: frames in, the file out.
pub struct Webm {
    codec: &'static str,
    size: [usize; 2],
    fps: u32,
    /// Frames so far: (the encoded frame, key frame).
    frames: Vec<(Vec<u8>, bool)>,
}

impl Webm {
    /// A file of `size` pixels at `fps` frames per second, `codec` its Matroska codec ID
    /// (`V_VP8`, `V_VP9`).
    pub fn new(codec: &'static str, size: [usize; 2], fps: u32) -> anyhow::Result<Self> {
        if size.iter().any(|&s| s == 0 || s > 16_384) || fps == 0 {
            bail!(
                "a video of {}×{} pixels at {fps} frames/s cannot be written",
                size[0],
                size[1]
            );
        }
        Ok(Self {
            codec,
            size,
            fps,
            frames: Vec::new(),
        })
    }

    /// Adds the next encoded frame.
    pub fn push(&mut self, frame: Vec<u8>, key: bool) {
        self.frames.push((frame, key));
    }

    /// The instant of frame `i`, ms.
    fn at_ms(&self, i: usize) -> u64 {
        (i as u64 * 1000 + u64::from(self.fps) / 2) / u64::from(self.fps)
    }

    /// The file.
    pub fn finish(self) -> anyhow::Result<Vec<u8>> {
        if !self.frames.first().is_some_and(|f| f.1) {
            bail!("the encoded video does not start with a key frame");
        }
        let header = element(
            id::EBML,
            &[
                uint(id::EBML_VERSION, 1),
                uint(id::EBML_READ_VERSION, 1),
                uint(id::EBML_MAX_ID_LENGTH, 4),
                uint(id::EBML_MAX_SIZE_LENGTH, 8),
                element(id::DOC_TYPE, b"webm"),
                uint(id::DOC_TYPE_VERSION, 4),
                uint(id::DOC_TYPE_READ_VERSION, 2),
            ]
            .concat(),
        );
        let frame_ms = 1000.0 / f64::from(self.fps);
        let info = element(
            id::INFO,
            &[
                uint(id::TIMESTAMP_SCALE, 1_000_000),
                element(
                    id::DURATION,
                    &(self.frames.len() as f64 * frame_ms).to_be_bytes(),
                ),
                element(id::MUXING_APP, b"Sphere Lab"),
                element(id::WRITING_APP, b"Sphere Lab"),
            ]
            .concat(),
        );
        let tracks = element(
            id::TRACKS,
            &element(
                id::TRACK_ENTRY,
                &[
                    uint(id::TRACK_NUMBER, 1),
                    uint(id::TRACK_UID, 1),
                    uint(id::TRACK_TYPE, 1),
                    uint(id::FLAG_LACING, 0),
                    uint(id::DEFAULT_DURATION, 1_000_000_000 / u64::from(self.fps)),
                    element(id::CODEC_ID, self.codec.as_bytes()),
                    element(
                        id::VIDEO,
                        &[
                            uint(id::PIXEL_WIDTH, self.size[0] as u64),
                            uint(id::PIXEL_HEIGHT, self.size[1] as u64),
                        ]
                        .concat(),
                    ),
                ]
                .concat(),
            ),
        );
        let mut body = [info, tracks].concat();
        let mut cues = Vec::new();
        let mut cluster: Option<(u64, Vec<u8>)> = None;
        for (i, (frame, key)) in self.frames.iter().enumerate() {
            let at = self.at_ms(i);
            let full = cluster
                .as_ref()
                .is_some_and(|(start, _)| at - start >= CLUSTER_SPAN_MS);
            if *key || full {
                if let Some((start, blocks)) = cluster.take() {
                    body.extend(close_cluster(start, &blocks));
                }
                if *key {
                    cues.push((at, body.len() as u64));
                }
                cluster = Some((at, Vec::new()));
            }
            let (start, blocks) = cluster.as_mut().context("no cluster open")?;
            let offset = i16::try_from(at - *start).context("a block too far from its cluster")?;
            let mut block = vec![0x81]; // track 1
            block.extend_from_slice(&offset.to_be_bytes());
            block.push(if *key { 0x80 } else { 0 });
            block.extend_from_slice(frame);
            blocks.extend(element(id::SIMPLE_BLOCK, &block));
        }
        if let Some((start, blocks)) = cluster.take() {
            body.extend(close_cluster(start, &blocks));
        }
        let cue_points: Vec<u8> = cues
            .iter()
            .flat_map(|&(at, position)| {
                element(
                    id::CUE_POINT,
                    &[
                        uint(id::CUE_TIME, at),
                        element(
                            id::CUE_TRACK_POSITIONS,
                            &[
                                uint(id::CUE_TRACK, 1),
                                uint(id::CUE_CLUSTER_POSITION, position),
                            ]
                            .concat(),
                        ),
                    ]
                    .concat(),
                )
            })
            .collect();
        body.extend(element(id::CUES, &cue_points));
        Ok([header, element(id::SEGMENT, &body)].concat())
    }
}

fn close_cluster(start: u64, blocks: &[u8]) -> Vec<u8> {
    element(
        id::CLUSTER,
        &[uint(id::TIMESTAMP, start), blocks.to_vec()].concat(),
    )
}

/// An element: its ID, its size as an 8-byte EBML variable-length integer, its body.
fn element(id: u32, body: &[u8]) -> Vec<u8> {
    let id_bytes = id.to_be_bytes();
    let skip = id_bytes.iter().take_while(|&&b| b == 0).count();
    let mut out = id_bytes[skip..].to_vec();
    out.extend_from_slice(&(body.len() as u64 | 1 << 56).to_be_bytes());
    out.extend_from_slice(body);
    out
}

/// An unsigned integer element, in as few bytes as it needs.
fn uint(id: u32, value: u64) -> Vec<u8> {
    let bytes = value.to_be_bytes();
    let skip = bytes.iter().take_while(|&&b| b == 0).count().min(7);
    element(id, &bytes[skip..])
}
