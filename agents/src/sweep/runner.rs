//! Running a sweep: every (pre-grasp, trial) of a shard, in parallel with rayon, appended to the
//! shard's files in global-index order as chunks complete, resumable after a kill.
//!
//! Determinism: a trial's result depends only on its seeds ([`TrialSeeds::derive`] from the root
//! seed, the pre-grasp's angles and the trial number) and the world config, never on the worker
//! that ran it. Results of a chunk are collected in order before they are written, so the files
//! are byte-identical for any thread count, chunk size or interruption pattern.
//!
//! Crash safety: a chunk's trace blocks and then their checksums are appended and synced before
//! its CSV rows, and a CSV row is the commit record. On start the complete CSV rows are read back
//! and checked against the shard's work list and the trace checksums, a partial last row is cut,
//! and the traces file is cut to the end of the last committed block; the run continues with the
//! next trial. One process writes a directory at a time ([`DirLock`]).

use std::io::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::config::{FORMAT_VERSION, Shard, SweepConfig, SweepFiles, SweepManifest};
use super::integrity::{
    CRC_HEADER_LEN, CRC_MAGIC, block_crc, check_rows, encode_sums, read_sums, trace_crcs,
    verify_sums,
};
use super::record::{HEADER, TrialRecord, parse_csv};
use super::trace::{TraceEncoder, TraceScale};
use crate::error::{Result, format_err, invalid, io};
use mogt_envs::grasp::{PreGrasp, PreGraspSet, SfrTrial, TrialSeeds};
use mogt_envs::world::SensorFrame;
use mogt_mdp::io::{DirLock, check_output_dir, write_atomic};

/// Runs single trials; one `Worker` (e.g. a physics world) per thread.
pub trait TrialRunner: Sync {
    /// Per-thread state.
    type Worker: Send;

    /// A fresh worker.
    ///
    /// # Errors
    /// Building the worker failed.
    fn worker(&self) -> Result<Self::Worker>;

    /// Runs one trial from `pregrasp` with `seeds`, calling `on_step` with each step's sensors.
    ///
    /// # Errors
    /// The trial failed.
    fn run(
        &self,
        worker: &mut Self::Worker,
        pregrasp: &PreGrasp,
        seeds: TrialSeeds,
        on_step: &mut dyn FnMut(&SensorFrame),
    ) -> Result<SfrTrial>;

    /// Quantisation scales for the traces this runner produces.
    fn trace_scale(&self) -> TraceScale;

    /// Runs one synergy trial (pre-grasp -> end-grasp) on pile `pile_seed`; `None` when the
    /// runner cannot (the default).
    ///
    /// # Errors
    /// The trial failed.
    fn run_synergy(
        &self,
        _worker: &mut Self::Worker,
        _pregrasp: &PreGrasp,
        _synergy: &mogt_envs::grasp::Synergy,
        _pile_seed: u64,
    ) -> Result<Option<SfrTrial>> {
        Ok(None)
    }
}

/// A [`TrialRunner`] from a closure with no per-thread state: stand-in physics for tests and
/// benchmarks of the sweep and the selection, or a replay of recorded outcomes.
pub struct FnRunner<F> {
    run: F,
    scale: TraceScale,
}

/// The closure of a [`FnRunner`]: one trial from a pre-grasp and seeds, frames to `on_step`.
pub trait TrialFn:
    Fn(&PreGrasp, TrialSeeds, &mut dyn FnMut(&SensorFrame)) -> Result<SfrTrial> + Sync
{
}
impl<F> TrialFn for F where
    F: Fn(&PreGrasp, TrialSeeds, &mut dyn FnMut(&SensorFrame)) -> Result<SfrTrial> + Sync
{
}

impl<F: TrialFn> FnRunner<F> {
    /// A runner calling `run` for each trial; traces quantised with full scales 10 N / 1.
    pub fn new(run: F) -> Self {
        Self {
            run,
            scale: TraceScale {
                taxel_full_scale: 10.0,
                strain_full_scale: 1.0,
            },
        }
    }
}

impl<F: TrialFn> TrialRunner for FnRunner<F> {
    type Worker = ();

    fn worker(&self) -> Result<()> {
        Ok(())
    }

    fn run(
        &self,
        _: &mut (),
        pregrasp: &PreGrasp,
        seeds: TrialSeeds,
        on_step: &mut dyn FnMut(&SensorFrame),
    ) -> Result<SfrTrial> {
        (self.run)(pregrasp, seeds, on_step)
    }

    fn trace_scale(&self) -> TraceScale {
        self.scale
    }
}

/// A pool of workers shared by rayon threads (taken and returned per chunk).
struct Pool<W> {
    free: Mutex<Vec<W>>,
}

impl<W> Pool<W> {
    fn take(&self, make: impl FnOnce() -> Result<W>) -> Result<W> {
        let got = self.free.lock().map_or(None, |mut v| v.pop());
        match got {
            Some(w) => Ok(w),
            None => make(),
        }
    }

    fn put(&self, w: W) {
        if let Ok(mut v) = self.free.lock() {
            v.push(w);
        }
    }
}

/// How to run (none of it changes the records).
pub struct RunOptions<'a> {
    /// Trials per chunk written at once. Default 64.
    pub chunk: usize,
    /// Checked between chunks; when set the run stops (resumable).
    pub stop: Option<&'a AtomicBool>,
    /// Stop after this many trials of this run (for tests of resumption).
    pub max_new_trials: Option<usize>,
    /// Called after every chunk with (trials done, trials in the shard).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    /// Continue a directory that holds data but no manifest, as this configuration.
    pub force: bool,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            chunk: 64,
            stop: None,
            max_new_trials: None,
            progress: None,
            force: false,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSummary {
    /// Trials in the shard.
    pub total: usize,
    /// Trials that were already on disk when the run started.
    pub resumed: usize,
    /// Trials on disk now.
    pub done: usize,
}

impl RunSummary {
    /// Whether every trial of the shard is on disk.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.done == self.total
    }
}

/// Fails when `files` hold trial data but no manifest: their configuration is unknown, and
/// adopting them under this run's would mislabel them.
fn refuse_orphan_data(files: &SweepFiles) -> Result<()> {
    for p in [&files.trials, &files.traces, &files.sums] {
        if std::fs::metadata(p).is_ok_and(|m| m.len() > 0) {
            return Err(invalid(
                "out",
                format!(
                    "{} holds sweep data but no {}, so its configuration is unknown; use another \
                     directory, or --force to continue it as this configuration",
                    p.display(),
                    files.manifest.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The (pre-grasp index, trial) pairs of `shard`, in global-index order.
#[must_use]
pub fn work_list(set: &PreGraspSet, trials: u32, shard: Shard) -> Vec<(u32, u32)> {
    let t = u64::from(trials);
    (0..set.len() as u64 * t)
        .filter(|&g| shard.owns(g))
        .map(|g| ((g / t) as u32, (g % t) as u32))
        .collect()
}

/// Reads what a previous run left, checks it against the work list, the traces and their
/// checksums, and cuts any partial tail. Returns the number of committed trials and the end of
/// the committed traces.
fn recover(files: &SweepFiles, work: &[(u32, u32)], scale: TraceScale) -> Result<(usize, u64)> {
    let (records, complete) = match std::fs::read_to_string(&files.trials) {
        Ok(text) => parse_csv(&text, &files.trials)?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Vec::new(), 0),
        Err(e) => return Err(io(&files.trials)(e)),
    };
    let end = check_rows(&records, work, &files.trials)?;
    // Cut a partial CSV line (or write the header into a new/empty file).
    if complete == 0 {
        write_atomic(&files.trials, format!("{HEADER}\n").as_bytes())?;
    } else {
        cut(&files.trials, complete as u64)?;
    }
    // Traces: keep the header and the committed blocks.
    let have = std::fs::metadata(&files.traces).map_or(0, |m| m.len());
    if have == 0 && records.is_empty() {
        write_atomic(&files.traces, &scale.header())?;
    } else {
        let mut h = [0u8; 16];
        let mut f = std::fs::File::open(&files.traces).map_err(io(&files.traces))?;
        std::io::Read::read_exact(&mut f, &mut h).map_err(io(&files.traces))?;
        if TraceScale::from_header(&h)? != scale {
            return Err(format_err(
                &files.traces,
                "trace scales differ from this run's",
            ));
        }
    }
    let crcs = trace_crcs(&files.traces, &records, end)?;
    match read_sums(&files.sums)? {
        Some(sums) => {
            verify_sums(&crcs, &sums, &files.sums)?;
            cut(&files.sums, CRC_HEADER_LEN + 4 * records.len() as u64)?;
        }
        // New, or written before checksums existed: checksum the blocks that are there.
        None => {
            let mut bytes = CRC_MAGIC.to_vec();
            bytes.extend(encode_sums(&crcs));
            write_atomic(&files.sums, &bytes)?;
        }
    }
    cut(&files.traces, end)?;
    Ok((records.len(), end))
}

/// Truncates `path` to `len` bytes and syncs it.
fn cut(path: &Path, len: u64) -> Result<()> {
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(io(path))?;
    f.set_len(len).and_then(|()| f.sync_all()).map_err(io(path))
}

/// Appends `bytes` to `file` and syncs the data, so what follows it on disk is written after.
fn append_synced(file: &mut std::fs::File, bytes: &[u8], path: &Path) -> Result<()> {
    file.write_all(bytes)
        .and_then(|()| file.sync_data())
        .map_err(io(path))
}

/// Opens `path` for appending.
fn open_append(path: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io(path))
}

/// Runs (or resumes) shard `shard` of the sweep `config` into `dir`.
///
/// # Errors
/// A config mismatch with what `dir` holds, corrupt files, or a failed trial. A run stopped
/// early (stop flag, `max_new_trials`) returns `Ok` with `done < total`; its files are
/// consistent and a rerun resumes it.
pub fn run_sweep<R: TrialRunner>(
    dir: &Path,
    config: &SweepConfig,
    shard: Shard,
    runner: &R,
    opts: &RunOptions<'_>,
) -> Result<RunSummary> {
    config.validate()?;
    if opts.chunk == 0 {
        return Err(invalid("chunk", "must be at least 1"));
    }
    let set = config.grid.build()?;
    // Everything is validated (the scene by building a world) before anything is written.
    let first = runner.worker()?;
    check_output_dir(dir)?;
    let _lock = DirLock::acquire(dir)?;
    let files = SweepFiles::new(dir, shard);
    let manifest = SweepManifest {
        format: FORMAT_VERSION,
        shard,
        config: config.clone(),
    };
    if files.manifest.exists() {
        SweepManifest::load(&files.manifest)?.ensure_same(&manifest, &files.manifest)?;
    } else {
        if !opts.force {
            refuse_orphan_data(&files)?;
        }
        manifest.save(&files.manifest)?;
    }
    let work = work_list(&set, config.trials, shard);
    let scale = runner.trace_scale();
    let (resumed, mut end) = recover(&files, &work, scale)?;
    let mut csv = open_append(&files.trials)?;
    let mut bin = open_append(&files.traces)?;
    let mut sums = open_append(&files.sums)?;
    let pool = Pool {
        free: Mutex::new(vec![first]),
    };
    let mut done = resumed;
    let limit = opts
        .max_new_trials
        .map_or(work.len(), |m| (resumed + m).min(work.len()));
    let chunk = opts.chunk;
    if let Some(p) = opts.progress {
        p(done, work.len());
    }
    while done < limit {
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            break;
        }
        let items = &work[done..(done + chunk).min(limit)];
        let results: Vec<Result<(SfrTrial, Vec<u8>)>> = items
            .par_iter()
            .map(|&(pid, trial)| {
                let p = set.items()[pid as usize];
                let seeds = TrialSeeds::derive(config.seed, p.key(), u64::from(trial));
                let mut w = pool.take(|| runner.worker())?;
                let mut enc = TraceEncoder::new(scale);
                enc.clear();
                let r = if config.traces {
                    runner.run(&mut w, &p, seeds, &mut |f| enc.push(f))
                } else {
                    runner.run(&mut w, &p, seeds, &mut |_| {})
                };
                pool.put(w);
                let block = if config.traces {
                    enc.block().to_vec()
                } else {
                    Vec::new()
                };
                r.map(|t| (t, block))
            })
            .collect();
        let mut rows = String::new();
        let mut blocks = Vec::new();
        let mut crcs = Vec::with_capacity(items.len());
        for (&(pid, trial), r) in items.iter().zip(results) {
            let (t, block) = r?;
            let p = set.items()[pid as usize];
            TrialRecord::new(&p, trial, &t, end, block.len() as u32).write_csv(&mut rows);
            end += block.len() as u64;
            crcs.push(block_crc(&block));
            blocks.extend_from_slice(&block);
        }
        // Commit order: blocks, their checksums, then the rows that point at them, each synced.
        append_synced(&mut bin, &blocks, &files.traces)?;
        append_synced(&mut sums, &encode_sums(&crcs), &files.sums)?;
        append_synced(&mut csv, rows.as_bytes(), &files.trials)?;
        done += items.len();
        if let Some(p) = opts.progress {
            p(done, work.len());
        }
    }
    Ok(RunSummary {
        total: work.len(),
        resumed,
        done,
    })
}
