//! Merging shards into one sweep, and loading a sweep directory for the statistics.

use std::path::{Path, PathBuf};

use super::config::{Shard, SweepFiles, SweepManifest};
use super::integrity::{CRC_MAGIC, block_crc, encode_sums, verify_sweep};
use super::record::{HEADER, TrialRecord, read_csv};
use super::runner::work_list;
use super::trace::{HEADER_LEN, TraceScale, decode_block};
use crate::error::{Result, format_err, invalid, io};
use mogt_envs::grasp::PreGraspSet;
use mogt_envs::world::SensorFrame;
use mogt_mdp::io::{DirLock, LOCK_FILE, check_output_dir, sync_dir, write_atomic};

/// Finds the shard manifests (`sweep.shard-I-of-N.json`) in `dirs`.
fn shard_manifests(dirs: &[PathBuf]) -> Result<Vec<(PathBuf, SweepManifest)>> {
    let mut out = Vec::new();
    for d in dirs {
        for e in std::fs::read_dir(d).map_err(io(d))? {
            let p = e.map_err(io(d))?.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.starts_with("sweep.shard-") && name.ends_with(".json") {
                let m = SweepManifest::load(&p)?;
                out.push((d.clone(), m));
            }
        }
    }
    Ok(out)
}

/// Merges complete shards found in `inputs` into a whole sweep in `out`: `trials.csv` in global
/// order with trace offsets into the new `traces.bin`, its checksums, and `sweep.json`. The
/// result is byte-identical to an unsharded run of the same config. `out` must be empty or hold
/// this same sweep; it is locked while the merge writes.
///
/// # Errors
/// Missing, duplicate, incomplete, corrupt or mismatched shards; a non-empty `out` holding
/// something else; `out` locked by another process.
pub fn merge_shards(inputs: &[PathBuf], out: &Path) -> Result<usize> {
    let found = shard_manifests(inputs)?;
    let Some((_, first)) = found.first() else {
        return Err(invalid(
            "merge.inputs",
            "no sweep.shard-I-of-N.json in the given directories",
        ));
    };
    let count = first.shard.count;
    let mut by_index: Vec<Option<PathBuf>> = vec![None; count as usize];
    for (dir, m) in &found {
        let whole = SweepManifest {
            shard: first.shard,
            ..m.clone()
        };
        first.ensure_same(&whole, &dir.join("sweep.json"))?;
        if m.shard.count != count {
            return Err(invalid("merge.inputs", "shards of different counts"));
        }
        let slot = &mut by_index[m.shard.index as usize];
        if slot.is_some() {
            return Err(invalid(
                "merge.inputs",
                format!("shard {}/{count} found twice", m.shard.index),
            ));
        }
        *slot = Some(dir.clone());
    }
    let config = first.config.clone();
    let set = config.grid.build()?;
    let mut rows: Vec<(TrialRecord, Vec<u8>)> = Vec::new();
    let mut scale: Option<[u8; 16]> = None;
    for (i, dir) in by_index.iter().enumerate() {
        let dir = dir
            .as_ref()
            .ok_or_else(|| invalid("merge.inputs", format!("shard {i}/{count} missing")))?;
        let shard = Shard {
            index: i as u32,
            count,
        };
        let files = SweepFiles::new(dir, shard);
        let recs = read_csv(&files.trials)?;
        let work = work_list(&set, config.trials, shard);
        verify_sweep(&recs, &work, &files)?;
        if recs.len() != work.len() {
            return Err(format_err(
                &files.trials,
                "shard is incomplete; rerun it to finish",
            ));
        }
        let bin = std::fs::read(&files.traces).map_err(io(&files.traces))?;
        let h: [u8; 16] = bin
            .get(..16)
            .and_then(|h| h.try_into().ok())
            .ok_or_else(|| format_err(&files.traces, "no header"))?;
        TraceScale::from_header(&h)?;
        if scale.is_some_and(|s| s != h) {
            return Err(format_err(
                &files.traces,
                "trace scales differ between shards",
            ));
        }
        scale = Some(h);
        for r in recs {
            let a = r.trace_offset as usize;
            let block = bin
                .get(a..a + r.trace_len as usize)
                .ok_or_else(|| format_err(&files.traces, "truncated"))?;
            rows.push((r, block.to_vec()));
        }
    }
    let t = u64::from(config.trials);
    rows.sort_by_key(|(r, _)| u64::from(r.pregrasp_id) * t + u64::from(r.trial));
    let merged = SweepManifest {
        shard: Shard::WHOLE,
        ..first.clone()
    };
    check_output_dir(out)?;
    let _lock = DirLock::acquire(out)?;
    let files = SweepFiles::new(out, Shard::WHOLE);
    refuse_other_contents(out, &files, &merged)?;
    let mut csv = format!("{HEADER}\n");
    let mut bin = scale.map_or_else(Vec::new, |h| h.to_vec());
    let mut sums = CRC_MAGIC.to_vec();
    for (r, block) in &rows {
        let r = TrialRecord {
            trace_offset: bin.len() as u64,
            ..r.clone()
        };
        r.write_csv(&mut csv);
        bin.extend_from_slice(block);
        sums.extend(encode_sums(&[block_crc(block)]));
    }
    // The manifest goes first and last: without it a half-merged directory is refused by
    // resume and select instead of being taken for a finished sweep.
    if files.manifest.exists() {
        std::fs::remove_file(&files.manifest).map_err(io(&files.manifest))?;
        sync_dir(out)?;
    }
    write_atomic(&files.traces, &bin)?;
    write_atomic(&files.sums, &sums)?;
    write_atomic(&files.trials, csv.as_bytes())?;
    merged.save(&files.manifest)?;
    Ok(rows.len())
}

/// Fails unless `out` is empty (but for a lock file) or holds the same whole sweep as `merged`.
fn refuse_other_contents(out: &Path, files: &SweepFiles, merged: &SweepManifest) -> Result<()> {
    if files.manifest.exists() {
        return SweepManifest::load(&files.manifest)?.ensure_same(merged, &files.manifest);
    }
    for e in std::fs::read_dir(out).map_err(io(out))? {
        let name = e.map_err(io(out))?.file_name();
        if name != LOCK_FILE {
            return Err(invalid(
                "out",
                format!(
                    "{} is not empty and holds no sweep.json of this sweep (found {}); merge \
                     into an empty directory",
                    out.display(),
                    name.to_string_lossy()
                ),
            ));
        }
    }
    Ok(())
}

/// A loaded sweep: manifest, pre-grasp set and records.
#[derive(Debug, Clone)]
pub struct SweepData {
    /// The directory.
    pub dir: PathBuf,
    /// The manifest.
    pub manifest: SweepManifest,
    /// The pre-grasp set of the config's grid.
    pub set: PreGraspSet,
    /// The records, in file order.
    pub records: Vec<TrialRecord>,
}

impl SweepData {
    /// Loads the whole (or merged) sweep in `dir`, checking its rows, trace offsets and lengths
    /// and trace checksums as a resume would.
    ///
    /// # Errors
    /// Missing files, format errors, records outside the grid, duplicated or misplaced rows,
    /// missing or corrupt traces.
    pub fn load(dir: &Path) -> Result<Self> {
        let files = SweepFiles::new(dir, Shard::WHOLE);
        let manifest = SweepManifest::load(&files.manifest)?;
        let set = manifest.config.grid.build()?;
        let records = read_csv(&files.trials)?;
        if let Some(r) = records.iter().find(|r| r.pregrasp_id as usize >= set.len()) {
            return Err(format_err(
                &files.trials,
                format!("pre-grasp id {} outside the grid", r.pregrasp_id),
            ));
        }
        // The checks resume makes: rows in order, no duplicates, traces present and intact.
        let work = work_list(&set, manifest.config.trials, Shard::WHOLE);
        verify_sweep(&records, &work, &files)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            set,
            records,
        })
    }

    /// Whether every trial of the config is present.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.records.len() == self.set.len() * self.manifest.config.trials as usize
    }

    /// The sensor trace of `record` (frames with the pre-grasp filled in).
    ///
    /// # Errors
    /// I/O or format errors.
    pub fn trace(&self, record: &TrialRecord) -> Result<Vec<SensorFrame>> {
        let files = SweepFiles::new(&self.dir, Shard::WHOLE);
        let mut f = std::fs::File::open(&files.traces).map_err(io(&files.traces))?;
        let mut h = [0u8; 16];
        std::io::Read::read_exact(&mut f, &mut h).map_err(io(&files.traces))?;
        let scale = TraceScale::from_header(&h)?;
        if record.trace_offset < HEADER_LEN {
            return Err(format_err(&files.traces, "trace offset inside the header"));
        }
        std::io::Seek::seek(&mut f, std::io::SeekFrom::Start(record.trace_offset))
            .map_err(io(&files.traces))?;
        let mut block = vec![0u8; record.trace_len as usize];
        std::io::Read::read_exact(&mut f, &mut block).map_err(io(&files.traces))?;
        let p = self.set.get(record.pregrasp_id)?.joints().map(|v| v as f32);
        decode_block(&block, scale, p.to_array())
    }
}
