//! Every table policy (one grasp type per `transferred` = 0 .. n-1) of a solved Table III cell,
//! evaluated exactly on its pile-aware model: the lifts / transfers Pareto front, and how many
//! tables need no more lifts *and* no more transfers than the cell's naive policy. It answers
//! whether any policy of that model could beat naive on both counts, whatever the reward.
//!
//! Run: `cargo run --release --example table3_pareto -- runs/q/solve/sim_sfr.json [source]`
//! (`source`: objects in the pile at the start, default 30; 4^10 tables take ~25 s).

use anyhow::{Context, Result, bail};
use mogt::pipeline::reproduce::solve::{SolvedCell, expand_table};
use mogt_mdp::{
    MdpView, OvershootReward, PileAction, PileMdp, PileModelSpec, PileTable, Semantics,
    policy_stats,
};

/// (expected lifts, expected transfers) of `table` from the start state.
fn evaluate(pile: &PileMdp, table: &[usize]) -> Result<(f64, f64)> {
    let stats = policy_stats(pile, &expand_table(pile, table)?)?;
    let s0 = pile.start();
    Ok((stats.expected_lifts[s0], stats.expected_transfers[s0]))
}

/// The model `solve` built for `cell` (its rewards do not enter lifts and transfers).
fn model_of(cell: &SolvedCell, n: u32, source: u32) -> Result<PileMdp> {
    let actions = cell
        .actions
        .iter()
        .enumerate()
        .map(|(a, name)| PileAction {
            name: name.clone(),
            probs: cell.probs[a].clone(),
            by_source: cell
                .by_pile
                .iter()
                .map(|p| PileTable {
                    max_left: p.max_left,
                    probs: p.probs[a].clone(),
                })
                .collect(),
            drop_probability: cell.drop_probability.get(a).copied().unwrap_or(0.0),
            cost: 0.0,
        })
        .collect();
    Ok(PileMdp::new(PileModelSpec {
        n,
        source,
        actions,
        drops_return: true,
        semantics: Semantics::Return,
        overshoot_reward: OvershootReward::Penalty,
        discount: 0.95,
        goal_reward: 100_000.0,
        overshoot_penalty: -1000.0,
        exhausted_penalty: -1000.0,
    })?)
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .context("usage: table3_pareto SOLVED_CELL.json [source]")?;
    let source: u32 = args.next().map_or(Ok(30), |s| s.parse())?;
    let text = std::fs::read_to_string(&path).with_context(|| path.clone())?;
    let cell: SolvedCell = serde_json::from_str(&text).with_context(|| path.clone())?;
    let naive = cell
        .policy("naive")
        .context("no naive policy in the cell")?;
    let n = naive.table.len() as u32;
    let k = cell.actions.len();
    if k == 0 {
        bail!("the cell has no actions");
    }
    let total = k
        .checked_pow(n)
        .filter(|&t| t <= 50_000_000)
        .context("too many tables to enumerate")?;
    let pile = model_of(&cell, n, source)?;
    let (nl, nt) = evaluate(&pile, &naive.table)?;
    let mut front: Vec<(f64, f64, Vec<usize>)> = Vec::new();
    let mut dominating = 0usize;
    let mut table = vec![0usize; n as usize];
    for code in 0..total {
        let mut x = code;
        for t in &mut table {
            *t = x % k;
            x /= k;
        }
        let (l, tr) = evaluate(&pile, &table)?;
        if l <= nl + 1e-12 && tr <= nt + 1e-12 {
            dominating += 1;
        }
        let beaten = front
            .iter()
            .any(|(fl, ft, _)| (*fl <= l && *ft < tr) || (*fl < l && *ft <= tr));
        if !beaten {
            front.retain(|(fl, ft, _)| !((l <= *fl && tr < *ft) || (l < *fl && tr <= *ft)));
            front.push((l, tr, table.clone()));
        }
    }
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("actions {:?}", cell.actions);
    println!("naive {:?}: {nl:.3} lifts, {nt:.3} transfers", naive.table);
    if let Some(m) = cell.policy("mdp") {
        let (ml, mt) = evaluate(&pile, &m.table)?;
        println!("mdp   {:?}: {ml:.3} lifts, {mt:.3} transfers", m.table);
    }
    println!("tables with lifts and transfers <= naive's (naive included): {dominating}");
    println!("Pareto front (lifts, transfers, table):");
    for (l, tr, t) in &front {
        println!("  {l:.3} {tr:.3} {t:?}");
    }
    Ok(())
}
