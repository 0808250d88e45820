//! Running a sweep: every (pre-grasp, trial) of a shard, in parallel with rayon, appended to the
//! shard's files in global-index order as chunks complete, resumable after a kill.
//!
//! Determinism: a trial's result depends only on its seeds ([`TrialSeeds::derive`] from the root
//! seed, the pre-grasp's angles and the trial number) and the world config, never on the worker
//! that ran it. Results of a chunk are collected in order before they are written, so the files
//! are byte-identical for any thread count, chunk size or interruption pattern.
//!
//! Crash safety: a chunk's trace blocks are appended and flushed before its CSV rows, and a CSV
//! row is the commit record. On start the complete CSV rows are read back and checked against the
//! shard's work list, a partial last row is cut, and the traces file is cut to the end of the
//! last committed block; the run continues with the next trial.

use std::io::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::config::{FORMAT_VERSION, Shard, SweepConfig, SweepFiles, SweepManifest};
use super::record::{HEADER, TrialRecord, parse_csv};
use super::trace::{HEADER_LEN, TraceEncoder, TraceScale};
use crate::error::{Result, format_err, io};
use mogt_envs::grasp::{PreGrasp, PreGraspSet, SfrTrial, TrialSeeds};
use mogt_envs::world::SensorFrame;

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
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            chunk: 64,
            stop: None,
            max_new_trials: None,
            progress: None,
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

/// The (pre-grasp index, trial) pairs of `shard`, in global-index order.
#[must_use]
pub fn work_list(set: &PreGraspSet, trials: u32, shard: Shard) -> Vec<(u32, u32)> {
    let t = u64::from(trials);
    (0..set.len() as u64 * t)
        .filter(|&g| shard.owns(g))
        .map(|g| ((g / t) as u32, (g % t) as u32))
        .collect()
}

/// Reads what a previous run left, checks it against the work list and cuts any partial tail.
/// Returns the number of committed trials and the end of the committed traces.
fn recover(files: &SweepFiles, work: &[(u32, u32)], scale: TraceScale) -> Result<(usize, u64)> {
    let (records, complete) = match std::fs::read_to_string(&files.trials) {
        Ok(text) => parse_csv(&text, &files.trials)?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Vec::new(), 0),
        Err(e) => return Err(io(&files.trials)(e)),
    };
    if records.len() > work.len() {
        return Err(format_err(
            &files.trials,
            "more rows than the shard has trials",
        ));
    }
    let mut end = HEADER_LEN;
    for (k, r) in records.iter().enumerate() {
        if (r.pregrasp_id, r.trial) != work[k] {
            return Err(format_err(
                &files.trials,
                format!("row {} is not trial {:?} of this shard", k + 2, work[k]),
            ));
        }
        if r.trace_offset != end {
            return Err(format_err(
                &files.trials,
                format!("row {}: trace offset {} != {end}", k + 2, r.trace_offset),
            ));
        }
        end += u64::from(r.trace_len);
    }
    // Cut a partial CSV line (or write the header into a new/empty file).
    if complete == 0 {
        std::fs::write(&files.trials, format!("{HEADER}\n")).map_err(io(&files.trials))?;
    } else {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&files.trials)
            .map_err(io(&files.trials))?;
        f.set_len(complete as u64).map_err(io(&files.trials))?;
    }
    // Traces: keep the header and the committed blocks.
    let have = std::fs::metadata(&files.traces).map_or(0, |m| m.len());
    if have < end {
        if have == 0 && records.is_empty() {
            std::fs::write(&files.traces, scale.header()).map_err(io(&files.traces))?;
        } else {
            return Err(format_err(
                &files.traces,
                format!("{have} bytes, the records need {end}"),
            ));
        }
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
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&files.traces)
            .map_err(io(&files.traces))?;
        f.set_len(end).map_err(io(&files.traces))?;
    }
    Ok((records.len(), end))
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
    let set = config.grid.build()?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let files = SweepFiles::new(dir, shard);
    let manifest = SweepManifest {
        format: FORMAT_VERSION,
        shard,
        config: config.clone(),
    };
    if files.manifest.exists() {
        SweepManifest::load(&files.manifest)?.ensure_same(&manifest, &files.manifest)?;
    } else {
        manifest.save(&files.manifest)?;
    }
    let work = work_list(&set, config.trials, shard);
    let scale = runner.trace_scale();
    let (resumed, mut end) = recover(&files, &work, scale)?;
    let mut csv = std::fs::OpenOptions::new()
        .append(true)
        .open(&files.trials)
        .map_err(io(&files.trials))?;
    let mut bin = std::fs::OpenOptions::new()
        .append(true)
        .open(&files.traces)
        .map_err(io(&files.traces))?;
    let pool = Pool {
        free: Mutex::new(Vec::new()),
    };
    let mut done = resumed;
    let limit = opts
        .max_new_trials
        .map_or(work.len(), |m| (resumed + m).min(work.len()));
    let chunk = opts.chunk.max(1);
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
        for (&(pid, trial), r) in items.iter().zip(results) {
            let (t, block) = r?;
            let p = set.items()[pid as usize];
            TrialRecord::new(&p, trial, &t, end, block.len() as u32).write_csv(&mut rows);
            end += block.len() as u64;
            blocks.extend_from_slice(&block);
        }
        bin.write_all(&blocks)
            .and_then(|()| bin.flush())
            .map_err(io(&files.traces))?;
        csv.write_all(rows.as_bytes())
            .and_then(|()| csv.flush())
            .map_err(io(&files.trials))?;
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
