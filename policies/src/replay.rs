//! The DQN replay buffer: a ring of transitions in flat preallocated arrays, sampled
//! uniformly with replacement into reused batch buffers (nothing is allocated per step).

use mogt_mdp::seed::Rng;
use rand::Rng as _;

/// A ring buffer of (obs, action, reward, next obs, terminated).
#[derive(Debug, Clone)]
pub struct Replay {
    cap: usize,
    d: usize,
    len: usize,
    pos: usize,
    obs: Vec<f32>,
    next: Vec<f32>,
    act: Vec<i64>,
    rew: Vec<f32>,
    term: Vec<bool>,
}

/// One sampled batch (buffers reused across samples).
#[derive(Debug, Clone, Default)]
pub struct ReplayBatch {
    /// `[B x D]` observations.
    pub obs: Vec<f32>,
    /// `[B x D]` next observations.
    pub next: Vec<f32>,
    /// `[B]` actions.
    pub act: Vec<i64>,
    /// `[B]` (scaled) rewards.
    pub rew: Vec<f32>,
    /// `[B]` terminated flags (no bootstrap).
    pub term: Vec<bool>,
}

impl Replay {
    /// An empty buffer of `cap` transitions of observation length `d`.
    #[must_use]
    pub fn new(cap: usize, d: usize) -> Self {
        let cap = cap.max(1);
        Self {
            cap,
            d,
            len: 0,
            pos: 0,
            obs: vec![0.0; cap * d],
            next: vec![0.0; cap * d],
            act: vec![0; cap],
            rew: vec![0.0; cap],
            term: vec![false; cap],
        }
    }

    /// Transitions stored.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition, overwriting the oldest when full.
    pub fn push(&mut self, obs: &[f32], act: i64, rew: f32, next: &[f32], term: bool) {
        let (p, d) = (self.pos, self.d);
        self.obs[p * d..(p + 1) * d].copy_from_slice(obs);
        self.next[p * d..(p + 1) * d].copy_from_slice(next);
        self.act[p] = act;
        self.rew[p] = rew;
        self.term[p] = term;
        self.pos = (p + 1) % self.cap;
        self.len = (self.len + 1).min(self.cap);
    }

    /// Samples `b` transitions uniformly (with replacement) into `out`.
    pub fn sample(&self, b: usize, rng: &mut Rng, out: &mut ReplayBatch) {
        let d = self.d;
        out.obs.clear();
        out.next.clear();
        out.act.clear();
        out.rew.clear();
        out.term.clear();
        if self.len == 0 {
            return;
        }
        for _ in 0..b {
            let i = rng.random_range(0..self.len);
            out.obs.extend_from_slice(&self.obs[i * d..(i + 1) * d]);
            out.next.extend_from_slice(&self.next[i * d..(i + 1) * d]);
            out.act.push(self.act[i]);
            out.rew.push(self.rew[i]);
            out.term.push(self.term[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mogt_mdp::seed::rng_from_seed;

    #[test]
    fn ring_overwrites_the_oldest_and_samples_only_stored_rows() {
        let mut r = Replay::new(3, 1);
        for i in 0..5 {
            let x = i as f32;
            r.push(&[x], i, x * 10.0, &[x + 0.5], i == 4);
        }
        assert_eq!(r.len(), 3);
        let mut b = ReplayBatch::default();
        r.sample(200, &mut rng_from_seed(1), &mut b);
        assert_eq!(b.act.len(), 200);
        // Only transitions 2, 3, 4 remain, each consistent across its fields.
        for k in 0..200 {
            let a = b.act[k];
            assert!((2..5).contains(&a), "{a}");
            assert_eq!(b.obs[k], a as f32);
            assert_eq!(b.next[k], a as f32 + 0.5);
            assert_eq!(b.rew[k], a as f32 * 10.0);
            assert_eq!(b.term[k], a == 4);
        }
        assert!((2..5).all(|a| b.act.contains(&a)));
    }
}
