//! The paper's figures the report puts beside ours (Tables I and III; Table II's are
//! `mogt_estimators::table::paper`).

/// Table I, the paper's BEPG pmf over 0..=4 spheres (10 real SFR trials per type).
pub const TABLE1_BEPG: [f64; 5] = [0.06, 0.16, 0.16, 0.42, 0.20];
/// Table I, the paper's MCPG pmf over 0..=4 spheres.
pub const TABLE1_MCPG: [f64; 5] = [0.80, 0.10, 0.10, 0.0, 0.0];

/// The paper's Table III (transfers, lifts) for (approach, routine, domain), where it has one.
#[must_use]
pub fn table3(approach: &str, routine: &str, domain: &str) -> Option<(f64, f64)> {
    match (approach, routine, domain) {
        ("naive", "sfr", "real") => Some((4.7, 5.4)),
        ("mdp", "sfr", "real") => Some((4.4, 4.9)),
        ("naive", "models", "real") => Some((4.2, 4.9)),
        ("mdp", "models", "real") => Some((4.1, 4.2)),
        ("mdp", "sfr", "sim") => Some((6.0, 7.6)),
        ("mdp", "models", "sim") => Some((5.9, 6.8)),
        ("single_ideal", _, _) => Some((10.0, 10.0)),
        _ => None,
    }
}

/// The paper's reductions of MDP-MOGT (estimation models, real) against single-object picking:
/// (transfers, lifts) in %, i.e. 1 - 4.1 / 10 and 1 - 4.2 / 10.
pub const REDUCTION: (f64, f64) = (59.0, 58.0);

/// The mean of a pmf.
#[must_use]
pub fn pmf_mean(p: &[f64]) -> f64 {
    p.iter().enumerate().map(|(k, q)| k as f64 * q).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_figures_are_consistent() {
        assert!(
            (pmf_mean(&TABLE1_BEPG) - 2.54).abs() < 1e-9,
            "the paper's 2.54"
        );
        assert!((TABLE1_MCPG.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let (t, l) = table3("mdp", "models", "real").unwrap_or_default();
        assert!((100.0 * (1.0 - t / 10.0) - REDUCTION.0).abs() < 1e-9);
        assert!((100.0 * (1.0 - l / 10.0) - REDUCTION.1).abs() < 1e-9);
        assert!(table3("naive", "sfr", "sim").is_none());
    }
}
