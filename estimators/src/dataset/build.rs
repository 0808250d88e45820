//! Building a dataset from a sweep directory's traces (the `final` labels), plus new synergy
//! trials of the selected grasp types (`synergy.rs`: final and counterfactual labels).

use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use mogt_agents::sweep::SweepData;
use mogt_agents::sweep::trace::{HEADER_LEN, TraceScale, decode_block};
use mogt_envs::world::{Domain, FEATURE_LEN};

use mogt_envs::grasp::GraspTypes;

use super::{Dataset, DatasetConfig, NOT_MEASURED, Routine, append_synergy_trials, split_trials};
use crate::error::{Result, format_err, invalid, io};

/// [`from_sweep_with`] with a progress bar on stderr.
///
/// # Errors
/// As [`from_sweep_with`].
pub fn from_sweep(
    sweep: &Path,
    config: &DatasetConfig,
    domain: Option<Domain>,
) -> Result<(Dataset, Domain)> {
    let bar = ProgressBar::new(0).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} trials ({eta})")
            .map_err(|e| invalid("progress", e.to_string()))?
            .progress_chars("=> "),
    );
    bar.set_message("reading traces");
    let out = from_sweep_with(sweep, config, domain, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    out
}

/// Reads every (selected) trial of the whole or merged sweep in `sweep` into rows: one per
/// recorded routine step, labelled with the trial's final count. `domain`, when given, must be
/// the sweep's. `progress` is called with (trials read, trials to read).
///
/// # Errors
/// Options that are not supported yet, a sweep without traces, a domain mismatch, corrupt
/// traces, no rows.
pub fn from_sweep_with(
    sweep: &Path,
    config: &DatasetConfig,
    domain: Option<Domain>,
    progress: &dyn Fn(usize, usize),
) -> Result<(Dataset, Domain)> {
    config.validate()?;
    let data = SweepData::load(sweep)?;
    let sweep_domain = data.manifest.config.scene.domain;
    if let Some(d) = domain.filter(|&d| d != sweep_domain) {
        return Err(invalid(
            "domain",
            format!(
                "--domain {d:?} but the sweep in {} was run in the {sweep_domain:?} domain \
                 (run a sweep whose scene.domain is {d:?})",
                sweep.display()
            ),
        ));
    }
    let traces = sweep.join("traces.bin");
    let bin = std::fs::read(&traces).map_err(io(&traces))?;
    let scale = TraceScale::from_header(bin.get(..HEADER_LEN as usize).unwrap_or(&[]))?;
    let records: Vec<_> = data
        .records
        .iter()
        .filter(|r| config.pregrasps.is_empty() || config.pregrasps.contains(&r.pregrasp_id))
        .collect();
    if records.is_empty() {
        return Err(invalid(
            "pregrasps",
            "no trial of the sweep is selected (empty sweep or no matching pre-grasp id)",
        ));
    }
    if records.iter().all(|r| r.trace_len == 0) {
        return Err(format_err(
            &traces,
            "the sweep has no sensor traces (it was run with --no-traces)",
        ));
    }
    let splits = split_trials(records.len(), config.split, config.seed);
    let domain_code = u8::from(sweep_domain == Domain::Real);
    let mut d = Dataset::default();
    let mut row = [0.0f32; FEATURE_LEN];
    for (t, r) in records.iter().enumerate() {
        let start = r.trace_offset as usize;
        let block = bin
            .get(start..start + r.trace_len as usize)
            .filter(|_| r.trace_offset >= HEADER_LEN)
            .ok_or_else(|| format_err(&traces, format!("trial {t}: block outside the file")))?;
        let pregrasp = data.set.get(r.pregrasp_id)?.joints().map(|v| v as f32);
        let label = u8::try_from(r.held).unwrap_or(u8::MAX);
        for (k, frame) in decode_block(block, scale, pregrasp.to_array())?
            .iter()
            .enumerate()
        {
            frame.write_features(&mut row);
            d.features.extend_from_slice(&row);
            d.trial.push(t as u32);
            d.tick.push(k as u32);
            d.pregrasp_id.push(r.pregrasp_id);
            d.routine.push(Routine::Sfr as u8);
            d.domain.push(domain_code);
            d.label_final.push(label);
            d.label_counterfactual.push(NOT_MEASURED);
            d.split.push(splits[t] as u8);
        }
        if t % 64 == 63 || t + 1 == records.len() {
            progress(t + 1, records.len());
        }
    }
    if let Some(path) = &config.grasps {
        let types = GraspTypes::load(Path::new(path))?;
        append_synergy_trials(
            &mut d,
            &types,
            &data.manifest.config.scene,
            config.synergy_trials,
            config.labels,
            config.counterfactual_every,
            config.split,
            config.seed,
            &|done, total| progress(records.len() + done, records.len() + total),
        )?;
    }
    d.validate()?;
    Ok((d, sweep_domain))
}
