//! An MP4 file (ISO/IEC 14496-12 and -15) of one H.264 video track, written whole when the
//! last frame is in: `ftyp`, then `moov` (so a player can start before the end arrives),
//! then `mdat`. The encoders give each frame as an Annex B byte stream (NAL units after start
//! codes, ISO/IEC 14496-10 annex B); the file stores them length-prefixed, with the sequence
//! and picture parameter sets in the `avcC` box.

use anyhow::{Context, bail};

/// NAL unit types (ISO/IEC 14496-10 table 7-1) the muxer treats apart.
const NAL_IDR: u8 = 5;
const NAL_SPS: u8 = 7;
const NAL_PPS: u8 = 8;
const NAL_AUD: u8 = 9;

/// An MP4 being written: frames in, the file out.
pub struct Mp4 {
    size: [u16; 2],
    fps: u32,
    sps: Option<Vec<u8>>,
    pps: Option<Vec<u8>>,
    /// Every frame's length-prefixed NAL units, back to back.
    data: Vec<u8>,
    /// Each frame's bytes in `data`.
    sizes: Vec<u32>,
    /// Each frame's duration in frame periods (more than 1 after a frame the encoder dropped).
    durations: Vec<u32>,
    /// 1-based numbers of the frames a decoder can start from.
    sync: Vec<u32>,
}

impl Mp4 {
    /// A file of `size` pixels at `fps` frames per second.
    pub fn new(size: [usize; 2], fps: u32) -> anyhow::Result<Self> {
        let side = |v: usize| u16::try_from(v).ok().filter(|v| *v > 0);
        let (Some(w), Some(h)) = (side(size[0]), side(size[1])) else {
            bail!(
                "a video of {}×{} pixels cannot be written",
                size[0],
                size[1]
            );
        };
        Ok(Self {
            size: [w, h],
            fps,
            sps: None,
            pps: None,
            data: Vec::new(),
            sizes: Vec::new(),
            durations: Vec::new(),
            sync: Vec::new(),
        })
    }

    /// Adds the next frame, an Annex B access unit. An empty one (a frame the encoder
    /// dropped) lengthens the previous frame instead.
    pub fn push_annex_b(&mut self, stream: &[u8]) -> anyhow::Result<()> {
        let start = self.data.len();
        let mut key = false;
        for nal in nal_units(stream) {
            match nal[0] & 0x1f {
                NAL_SPS => {
                    self.sps.get_or_insert_with(|| nal.to_vec());
                }
                NAL_PPS => {
                    self.pps.get_or_insert_with(|| nal.to_vec());
                }
                NAL_AUD => {}
                kind => {
                    key |= kind == NAL_IDR;
                    let len = u32::try_from(nal.len()).context("a NAL unit over 4 GB")?;
                    self.data.extend_from_slice(&len.to_be_bytes());
                    self.data.extend_from_slice(nal);
                }
            }
        }
        let bytes = self.data.len() - start;
        if bytes == 0 {
            match self.durations.last_mut() {
                Some(d) => *d += 1,
                None => bail!("the encoder gave nothing for the first frame"),
            }
            return Ok(());
        }
        self.sizes
            .push(u32::try_from(bytes).context("a frame over 4 GB")?);
        self.durations.push(1);
        if key {
            self.sync.push(self.sizes.len() as u32);
        }
        Ok(())
    }

    /// The file.
    pub fn finish(self) -> anyhow::Result<Vec<u8>> {
        let (Some(sps), Some(pps)) = (&self.sps, &self.pps) else {
            bail!("the encoder gave no sequence or picture parameter set");
        };
        if sps.len() < 4 || self.sync.first() != Some(&1) {
            bail!("the encoded video does not start with a key frame");
        }
        let ftyp = boxed(
            b"ftyp",
            &[
                &b"isom"[..],
                &0x200u32.to_be_bytes(),
                b"isom",
                b"iso2",
                b"avc1",
                b"mp41",
            ]
            .concat(),
        );
        // The one chunk of samples starts after ftyp, moov and mdat's header; moov's size does
        // not depend on the offset it holds.
        let moov_len = self.moov(sps, pps, 0).len();
        let offset = u32::try_from(ftyp.len() + moov_len + 8).context("header over 4 GB")?;
        let moov = self.moov(sps, pps, offset);
        let mdat = boxed(b"mdat", &self.data);
        Ok([ftyp, moov, mdat].concat())
    }

    fn moov(&self, sps: &[u8], pps: &[u8], offset: u32) -> Vec<u8> {
        let frames: u32 = self.durations.iter().sum();
        let movie_ms = (u64::from(frames) * 1000 / u64::from(self.fps)) as u32;
        let [w, h] = self.size.map(u32::from);
        let mvhd = full(
            b"mvhd",
            0,
            &[
                &[0u8; 8][..],
                &1000u32.to_be_bytes(),
                &movie_ms.to_be_bytes(),
                &0x0001_0000u32.to_be_bytes(),
                &0x0100u16.to_be_bytes(),
                &[0; 10],
                &MATRIX,
                &[0; 24],
                &2u32.to_be_bytes(),
            ]
            .concat(),
        );
        let tkhd = full(
            b"tkhd",
            3,
            &[
                &[0u8; 8][..],
                &1u32.to_be_bytes(),
                &[0; 4],
                &movie_ms.to_be_bytes(),
                &[0; 16],
                &MATRIX,
                &(w << 16).to_be_bytes(),
                &(h << 16).to_be_bytes(),
            ]
            .concat(),
        );
        let mdhd = full(
            b"mdhd",
            0,
            &[
                &[0u8; 8][..],
                &self.fps.to_be_bytes(),
                &frames.to_be_bytes(),
                &0x55c4u16.to_be_bytes(), // "und"
                &[0; 2],
            ]
            .concat(),
        );
        let hdlr = full(
            b"hdlr",
            0,
            &[&[0u8; 4][..], b"vide", &[0; 12], b"Sphere Lab\0"].concat(),
        );
        let vmhd = full(b"vmhd", 1, &[0; 8]);
        let dinf = boxed(
            b"dinf",
            &full(
                b"dref",
                0,
                &[&1u32.to_be_bytes()[..], &full(b"url ", 1, &[])].concat(),
            ),
        );
        let stbl = boxed(
            b"stbl",
            &[
                full(
                    b"stsd",
                    0,
                    &[&1u32.to_be_bytes()[..], &self.avc1(sps, pps)].concat(),
                ),
                full(b"stts", 0, &table(&runs(&self.durations))),
                full(
                    b"stss",
                    0,
                    &table(&self.sync.iter().map(|&s| [s]).collect::<Vec<_>>()),
                ),
                full(b"stsc", 0, &table(&[[1, self.sizes.len() as u32, 1]])),
                full(
                    b"stsz",
                    0,
                    &[
                        &0u32.to_be_bytes()[..],
                        &table(&self.sizes.iter().map(|&s| [s]).collect::<Vec<_>>()),
                    ]
                    .concat(),
                ),
                full(b"stco", 0, &table(&[[offset]])),
            ]
            .concat(),
        );
        let minf = boxed(b"minf", &[vmhd, dinf, stbl].concat());
        let mdia = boxed(b"mdia", &[mdhd, hdlr, minf].concat());
        let trak = boxed(b"trak", &[tkhd, mdia].concat());
        boxed(b"moov", &[mvhd, trak].concat())
    }

    /// The sample entry: the picture's size and the decoder's configuration record.
    fn avc1(&self, sps: &[u8], pps: &[u8]) -> Vec<u8> {
        let [w, h] = self.size;
        let avcc = boxed(
            b"avcC",
            &[
                // version, profile, compatibility and level from the SPS, 4-byte lengths.
                &[1, sps[1], sps[2], sps[3], 0xff, 0xe1][..],
                &(sps.len() as u16).to_be_bytes(),
                sps,
                &[1],
                &(pps.len() as u16).to_be_bytes(),
                pps,
            ]
            .concat(),
        );
        boxed(
            b"avc1",
            &[
                &[0u8; 6][..],
                &1u16.to_be_bytes(),
                &[0; 16],
                &w.to_be_bytes(),
                &h.to_be_bytes(),
                &0x0048_0000u32.to_be_bytes(),
                &0x0048_0000u32.to_be_bytes(),
                &[0; 4],
                &1u16.to_be_bytes(),
                &[0; 32],
                &0x0018u16.to_be_bytes(),
                &(-1i16).to_be_bytes(),
                &avcc,
            ]
            .concat(),
        )
    }
}

/// The identity transformation of a track (16.16 and 2.30 fixed point).
const MATRIX: [u8; 36] = {
    let mut m = [0u8; 36];
    m[1] = 1; // 0x00010000
    m[17] = 1; // 0x00010000
    m[32] = 0x40; // 0x40000000
    m
};

/// The NAL units of an Annex B stream, without their start codes.
fn nal_units(stream: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= stream.len() {
        if stream[i..i + 3] == [0, 0, 1] {
            starts.push(i + 3);
            i += 3;
        } else {
            i += 1;
        }
    }
    let ends: Vec<usize> = starts
        .iter()
        .skip(1)
        .map(|&s| s - 3)
        .chain(std::iter::once(stream.len()))
        .collect();
    starts.into_iter().zip(ends).filter_map(move |(s, e)| {
        // A four-byte start code leaves its leading zero on the unit before.
        let mut e = e;
        while e > s && stream[e - 1] == 0 {
            e -= 1;
        }
        (e > s).then(|| &stream[s..e])
    })
}

/// Consecutive equal durations as (count, duration) rows (`stts`).
fn runs(durations: &[u32]) -> Vec<[u32; 2]> {
    let mut rows: Vec<[u32; 2]> = Vec::new();
    for &d in durations {
        match rows.last_mut() {
            Some(row) if row[1] == d => row[0] += 1,
            _ => rows.push([1, d]),
        }
    }
    rows
}

/// A table box's body: its entry count, then the entries.
fn table<const N: usize>(rows: &[[u32; N]]) -> Vec<u8> {
    let mut out = (rows.len() as u32).to_be_bytes().to_vec();
    for v in rows.iter().flatten() {
        out.extend_from_slice(&v.to_be_bytes());
    }
    out
}

fn boxed(kind: &[u8; 4], body: &[u8]) -> Vec<u8> {
    let mut out = ((body.len() + 8) as u32).to_be_bytes().to_vec();
    out.extend_from_slice(kind);
    out.extend_from_slice(body);
    out
}

/// A full box: version 0, then `flags`.
fn full(kind: &[u8; 4], flags: u32, body: &[u8]) -> Vec<u8> {
    boxed(
        kind,
        &[&(flags & 0x00ff_ffff).to_be_bytes()[..], body].concat(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annex_b_splits_on_both_start_codes() {
        let stream = [
            0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 1, 0x65, 4, 5,
        ];
        let units: Vec<&[u8]> = nal_units(&stream).collect();
        assert_eq!(units, [&[0x67, 1, 2][..], &[0x68, 3], &[0x65, 4, 5]]);
    }

    #[test]
    fn a_dropped_frame_lengthens_the_one_before() {
        let mut mp4 = Mp4::new([16, 16], 30).unwrap();
        mp4.push_annex_b(&[
            0, 0, 1, 0x67, 0x42, 0, 0x1f, 0, 0, 1, 0x68, 1, 0, 0, 1, 0x65, 9,
        ])
        .unwrap();
        mp4.push_annex_b(&[]).unwrap();
        mp4.push_annex_b(&[0, 0, 1, 0x41, 7]).unwrap();
        assert_eq!(mp4.durations, [2, 1]);
        assert_eq!(mp4.sync, [1]);
        assert_eq!(runs(&mp4.durations), [[1, 2], [1, 1]]);
        assert!(mp4.finish().is_ok());
        let mut bad = Mp4::new([16, 16], 30).unwrap();
        assert!(bad.push_annex_b(&[]).is_err(), "nothing to lengthen");
        assert!(Mp4::new([0, 16], 30).is_err());
        assert!(Mp4::new([70_000, 16], 30).is_err());
    }
}
