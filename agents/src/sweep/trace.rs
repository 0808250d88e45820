//! Compact binary per-step sensor traces (`traces*.bin`).
//!
//! File: a 16-byte header (`b"MOGTTRC1"`, taxel full scale N as f32 LE, strain full scale N*m as
//! f32 LE), then one block per trial at the offset its CSV row names. Block: `u16` step count,
//! then per step: 7 joints as `u16` (0..=65535 over 0..pi rad), 3 strain gauges as `i16`
//! (-32767..=32767 over +-full scale), a `u8` count of non-zero taxels and per non-zero taxel its
//! index (`u8`, 0..96) and force (`u16` over 0..full scale). All little-endian. The pre-grasp
//! (7 of the 113 features) is in the CSV row, not repeated per step. Quantisation steps: 0.0028
//! deg, 3e-5 N*m, 1.5e-4 N at the default 10 N / 1 N*m scales. A typical step with a handful of
//! taxels in contact takes 30-60 bytes instead of 452 as f32 features.

use mogt_envs::world::{NUM_TAXELS, SensorFrame};

use crate::error::{Result, invalid};

/// Magic bytes at the start of a traces file.
pub const MAGIC: &[u8; 8] = b"MOGTTRC1";
/// Length of the file header, bytes.
pub const HEADER_LEN: u64 = 16;

/// Quantisation scales of a traces file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceScale {
    /// Taxel force mapped to 65535, N.
    pub taxel_full_scale: f32,
    /// Strain torque mapped to +-32767, N*m.
    pub strain_full_scale: f32,
}

impl TraceScale {
    /// The file header for these scales.
    #[must_use]
    pub fn header(&self) -> [u8; 16] {
        let mut h = [0u8; 16];
        h[..8].copy_from_slice(MAGIC);
        h[8..12].copy_from_slice(&self.taxel_full_scale.to_le_bytes());
        h[12..16].copy_from_slice(&self.strain_full_scale.to_le_bytes());
        h
    }

    /// Parses a file header.
    ///
    /// # Errors
    /// Wrong magic or non-positive scales.
    pub fn from_header(h: &[u8]) -> Result<Self> {
        if h.len() < 16 || &h[..8] != MAGIC {
            return Err(invalid("traces", "not a mogt traces file (bad magic)"));
        }
        let f = |i: usize| f32::from_le_bytes([h[i], h[i + 1], h[i + 2], h[i + 3]]);
        let s = Self {
            taxel_full_scale: f(8),
            strain_full_scale: f(12),
        };
        if !(s.taxel_full_scale > 0.0 && s.strain_full_scale > 0.0) {
            return Err(invalid("traces", "non-positive scale in header"));
        }
        Ok(s)
    }
}

/// Encodes one trial's steps into a reusable buffer (no allocation once it has grown).
#[derive(Debug, Clone)]
pub struct TraceEncoder {
    scale: TraceScale,
    buf: Vec<u8>,
    steps: u16,
}

impl TraceEncoder {
    /// An encoder for `scale`.
    #[must_use]
    pub fn new(scale: TraceScale) -> Self {
        Self {
            scale,
            buf: Vec::with_capacity(4096),
            steps: 0,
        }
    }

    /// Starts a new block.
    pub fn clear(&mut self) {
        self.buf.clear();
        self.buf.extend_from_slice(&[0, 0]);
        self.steps = 0;
    }

    /// Appends one step (steps beyond 65535 are dropped).
    pub fn push(&mut self, f: &SensorFrame) {
        if self.buf.is_empty() {
            self.clear();
        }
        if self.steps == u16::MAX {
            return;
        }
        self.steps += 1;
        for &q in &f.joints {
            let v = (q / std::f32::consts::PI * 65535.0)
                .round()
                .clamp(0.0, 65535.0) as u16;
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        for &s in &f.strain {
            let v = (s / self.scale.strain_full_scale * 32767.0)
                .round()
                .clamp(-32767.0, 32767.0) as i16;
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        let at = self.buf.len();
        self.buf.push(0);
        let mut n = 0u8;
        for (i, &t) in f.taxels.iter().enumerate() {
            let v = (t / self.scale.taxel_full_scale * 65535.0)
                .round()
                .clamp(0.0, 65535.0) as u16;
            if v > 0 {
                self.buf.push(i as u8);
                self.buf.extend_from_slice(&v.to_le_bytes());
                n += 1;
            }
        }
        self.buf[at] = n;
        self.buf[0..2].copy_from_slice(&self.steps.to_le_bytes());
    }

    /// The encoded block (empty if nothing was pushed since [`Self::clear`]: a 0-step block).
    #[must_use]
    pub fn block(&self) -> &[u8] {
        if self.buf.is_empty() {
            &[0, 0]
        } else {
            &self.buf
        }
    }
}

/// Decodes a block into sensor frames whose `pregrasp` field is `pregrasp`.
///
/// # Errors
/// A truncated or malformed block.
pub fn decode_block(
    block: &[u8],
    scale: TraceScale,
    pregrasp: [f32; 7],
) -> Result<Vec<SensorFrame>> {
    let bad = || invalid("traces", "truncated or malformed trace block");
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[u8]> {
        let s = block.get(at..at + n).ok_or_else(bad)?;
        at += n;
        Ok(s)
    };
    let b = take(2)?;
    let steps = u16::from_le_bytes([b[0], b[1]]);
    let mut out = Vec::with_capacity(steps as usize);
    for _ in 0..steps {
        let mut f = SensorFrame {
            pregrasp,
            ..SensorFrame::default()
        };
        for q in &mut f.joints {
            let b = take(2)?;
            *q = f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0 * std::f32::consts::PI;
        }
        for s in &mut f.strain {
            let b = take(2)?;
            *s = f32::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0 * scale.strain_full_scale;
        }
        let n = take(1)?[0];
        for _ in 0..n {
            let b = take(3)?;
            let i = b[0] as usize;
            if i >= NUM_TAXELS {
                return Err(bad());
            }
            f.taxels[i] =
                f32::from(u16::from_le_bytes([b[1], b[2]])) / 65535.0 * scale.taxel_full_scale;
        }
        out.push(f);
    }
    if at != block.len() {
        return Err(bad());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_within_quantisation() {
        let scale = TraceScale {
            taxel_full_scale: 10.0,
            strain_full_scale: 1.0,
        };
        let mut e = TraceEncoder::new(scale);
        e.clear();
        let mut f = SensorFrame {
            joints: [0.5, 1.0, 1.1, 2.4, 0.3, 0.2, 0.8],
            strain: [0.25, -0.5, 0.0],
            ..SensorFrame::default()
        };
        f.taxels[3] = 2.5;
        f.taxels[95] = 12.0; // clamped to the full scale
        e.push(&f);
        e.push(&SensorFrame::default());
        let block = e.block().to_vec();
        assert_eq!(block.len(), 2 + (14 + 6 + 1 + 6) + (14 + 6 + 1));
        let back = decode_block(&block, scale, [1.0; 7]).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in back[0].joints.iter().zip(&f.joints) {
            assert!((a - b).abs() < 5e-5);
        }
        assert!((back[0].strain[1] + 0.5).abs() < 1e-4);
        assert!((back[0].taxels[3] - 2.5).abs() < 2e-4);
        assert!((back[0].taxels[95] - 10.0).abs() < 1e-4);
        assert_eq!(back[0].pregrasp, [1.0; 7]);
        assert!(back[1].taxels.iter().all(|&t| t == 0.0));
        assert!(decode_block(&block[..block.len() - 1], scale, [0.0; 7]).is_err());
        let h = scale.header();
        assert_eq!(TraceScale::from_header(&h).unwrap(), scale);
        assert!(TraceScale::from_header(b"nope").is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn arbitrary_blocks_decode_or_fail_cleanly(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let scale = TraceScale { taxel_full_scale: 10.0, strain_full_scale: 1.0 };
            let _ = decode_block(&bytes, scale, [0.0; 7]);
        }

        #[test]
        fn encoded_frames_decode_within_quantisation(
            joints in proptest::array::uniform7(0.0f32..3.1),
            strain in proptest::array::uniform3(-1.0f32..1.0),
            taxels in proptest::collection::vec((0usize..96, 0.0f32..10.0), 0..20),
        ) {
            let scale = TraceScale { taxel_full_scale: 10.0, strain_full_scale: 1.0 };
            let mut f = SensorFrame { joints, strain, ..SensorFrame::default() };
            for (i, v) in taxels {
                f.taxels[i] = v;
            }
            let mut e = TraceEncoder::new(scale);
            e.clear();
            e.push(&f);
            let back = decode_block(e.block(), scale, [0.0; 7]).unwrap();
            prop_assert_eq!(back.len(), 1);
            for (a, b) in back[0].joints.iter().zip(&f.joints) {
                prop_assert!((a - b).abs() < 5e-5);
            }
            for (a, b) in back[0].taxels.iter().zip(&f.taxels) {
                prop_assert!((a - b).abs() < 2e-4);
            }
            for (a, b) in back[0].strain.iter().zip(&f.strain) {
                prop_assert!((a - b).abs() < 5e-5);
            }
        }
    }
}
