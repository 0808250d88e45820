//! Checks of a sweep's files against each other, shared by resume and by loading for `select`:
//! rows in work-list order with contiguous trace offsets, a traces file long enough for them,
//! and a CRC-32 per trace block in the sidecar `traces*.crc` (docs/reliability.md).
//!
//! Sidecar format: `b"MOGTCRC1"`, then one little-endian `u32` CRC-32 per trace block, in row
//! order. It is a separate file so `trials*.csv` and `traces*.bin` keep their format. Its entries
//! are written and synced after their blocks and before their CSV rows, so after a crash it holds
//! at least one entry per committed row. Sweeps written before it existed have none; resume
//! builds it from the traces present, and loading checks offsets and lengths only.

use std::io::{BufReader, Read as _};
use std::path::Path;

use super::record::TrialRecord;
use super::trace::HEADER_LEN;
use crate::error::{Result, format_err, io};

/// Magic bytes at the start of a checksum sidecar.
pub const CRC_MAGIC: &[u8; 8] = b"MOGTCRC1";
/// Length of the sidecar header, bytes.
pub const CRC_HEADER_LEN: u64 = 8;

/// The CRC-32 of one trace block.
#[must_use]
pub fn block_crc(block: &[u8]) -> u32 {
    crc32fast::hash(block)
}

/// The sidecar entries of `sums`, little-endian.
#[must_use]
pub fn encode_sums(sums: &[u32]) -> Vec<u8> {
    sums.iter().flat_map(|c| c.to_le_bytes()).collect()
}

/// Checks that `records` are the first `records.len()` trials of `work`, in order, with trace
/// blocks following each other from the end of the traces header. Returns the end of the last
/// block.
///
/// # Errors
/// [`crate::Error::Format`] naming the first bad row of `path` (rows count from line 2).
pub fn check_rows(records: &[TrialRecord], work: &[(u32, u32)], path: &Path) -> Result<u64> {
    if records.len() > work.len() {
        return Err(format_err(
            path,
            format!(
                "{} rows but the sweep has {} trials (duplicated rows? two writers?)",
                records.len(),
                work.len()
            ),
        ));
    }
    let mut end = HEADER_LEN;
    for (k, (r, w)) in records.iter().zip(work).enumerate() {
        if (r.pregrasp_id, r.trial) != *w {
            return Err(format_err(
                path,
                format!(
                    "row {} is pre-grasp {} trial {}, expected trial {w:?} (pre-grasp, trial)",
                    k + 2,
                    r.pregrasp_id,
                    r.trial
                ),
            ));
        }
        if r.trace_offset != end {
            return Err(format_err(
                path,
                format!("row {}: trace offset {} != {end}", k + 2, r.trace_offset),
            ));
        }
        end += u64::from(r.trace_len);
    }
    Ok(end)
}

/// Reads the CRC of every block of `records` from the traces file, which must be at least
/// `end` bytes long ([`check_rows`]' result).
///
/// # Errors
/// A traces file shorter than the records need, or I/O errors.
pub fn trace_crcs(traces: &Path, records: &[TrialRecord], end: u64) -> Result<Vec<u32>> {
    let have = std::fs::metadata(traces).map_err(io(traces))?.len();
    if have < end {
        return Err(format_err(
            traces,
            format!("{have} bytes, the records need {end}"),
        ));
    }
    let mut f = BufReader::new(std::fs::File::open(traces).map_err(io(traces))?);
    let mut skip = [0u8; HEADER_LEN as usize];
    f.read_exact(&mut skip).map_err(io(traces))?;
    let mut block = Vec::new();
    let mut out = Vec::with_capacity(records.len());
    for r in records {
        block.resize(r.trace_len as usize, 0);
        f.read_exact(&mut block).map_err(io(traces))?;
        out.push(block_crc(&block));
    }
    Ok(out)
}

/// The sidecar's entries, or `None` when the file does not exist or is empty. A partial last
/// entry (a kill mid-write) is dropped.
///
/// # Errors
/// A bad magic; I/O errors.
pub fn read_sums(path: &Path) -> Result<Option<Vec<u32>>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(path)(e)),
    };
    if bytes.is_empty() {
        return Ok(None);
    }
    if !bytes.starts_with(CRC_MAGIC) {
        return Err(format_err(
            path,
            "not a mogt trace checksum file (bad magic)",
        ));
    }
    Ok(Some(
        bytes[CRC_HEADER_LEN as usize..]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    ))
}

/// Compares the blocks' CRCs with the first `crcs.len()` sidecar entries.
///
/// # Errors
/// Fewer entries than blocks, or the first block whose CRC differs (naming its CSV row).
pub fn verify_sums(crcs: &[u32], sums: &[u32], sums_path: &Path) -> Result<()> {
    if sums.len() < crcs.len() {
        return Err(format_err(
            sums_path,
            format!("{} checksums for {} trace blocks", sums.len(), crcs.len()),
        ));
    }
    if let Some(k) = crcs.iter().zip(sums).position(|(a, b)| a != b) {
        return Err(format_err(
            sums_path,
            format!(
                "trace block of row {} does not match its checksum: the traces file is corrupt",
                k + 2
            ),
        ));
    }
    Ok(())
}

/// Every check a reader makes before trusting `records`: rows against `work`, trace lengths,
/// and the checksums when the sidecar exists.
///
/// # Errors
/// The first failed check.
pub fn verify_sweep(
    records: &[TrialRecord],
    work: &[(u32, u32)],
    files: &super::SweepFiles,
) -> Result<()> {
    let end = check_rows(records, work, &files.trials)?;
    let crcs = trace_crcs(&files.traces, records, end)?;
    if let Some(sums) = read_sums(&files.sums)? {
        verify_sums(&crcs, &sums, &files.sums)?;
    }
    Ok(())
}
