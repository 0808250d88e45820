//! Walker/Vose alias tables with integer thresholds: one `u64` draw gives one outcome, in
//! constant time and without branches on the probabilities.
//!
//! A table of `2^b` slots takes the slot from the high 32 bits of the draw and the coin from the
//! low 32 bits: `outcome = if low < thresh[slot] { slot } else { alias[slot] }`. Probabilities
//! are thus quantised to multiples of `2^-(32 + b)`; an outcome of probability 0 is never drawn.

/// One slot of an alias table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AliasSlot {
    /// Keep `slot` when the low 32 bits of the draw are below this (0 ..= 2^32).
    pub thresh: u64,
    /// The outcome drawn otherwise.
    pub alias: u32,
}

/// Where a table lives in a shared slot array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AliasRef {
    /// First slot.
    pub offset: u32,
    /// `32 - b` for a table of `2^b` slots.
    pub shift: u32,
}

const ONE: u64 = 1 << 32;

/// Appends the alias table of `probs` (non-negative, positive sum) to `slots`.
pub(crate) fn build(probs: &[f64], slots: &mut Vec<AliasSlot>) -> AliasRef {
    let len = probs.len().max(1);
    let bits = len.next_power_of_two().trailing_zeros();
    let k = 1usize << bits;
    let total: f64 = probs.iter().sum();
    let mut q: Vec<f64> = (0..k)
        .map(|i| probs.get(i).copied().unwrap_or(0.0) * k as f64 / total)
        .collect();
    let mut table = vec![
        AliasSlot {
            thresh: ONE,
            alias: 0,
        };
        k
    ];
    let mut small: Vec<usize> = (0..k).filter(|&i| q[i] < 1.0).collect();
    let mut large: Vec<usize> = (0..k).filter(|&i| q[i] >= 1.0).collect();
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        table[s] = AliasSlot {
            thresh: ((q[s] * ONE as f64).round() as u64).min(ONE),
            alias: l as u32,
        };
        q[l] -= 1.0 - q[s];
        if q[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // Leftovers have q ~ 1 up to rounding; an impossible outcome must still never be kept.
    let best = (0..k)
        .max_by(|&a, &b| q[a].total_cmp(&q[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    for i in small.into_iter().chain(large) {
        let possible = probs.get(i).is_some_and(|&p| p > 0.0);
        table[i] = if possible {
            AliasSlot {
                thresh: ONE,
                alias: i as u32,
            }
        } else {
            AliasSlot {
                thresh: 0,
                alias: best as u32,
            }
        };
    }
    let offset = slots.len() as u32;
    slots.extend(table);
    AliasRef {
        offset,
        shift: 32 - bits,
    }
}

/// Draws an outcome of the table `t` from the random word `r`.
#[inline(always)]
pub(crate) fn sample(slots: &[AliasSlot], t: AliasRef, r: u64) -> u32 {
    let slot = ((r >> 32) >> t.shift) as u32;
    let s = slots[(t.offset + slot) as usize];
    // A mask select, not a branch: the coin is random, so a branch mispredicts half the time.
    // keep = all ones iff low32(r) < thresh, from the sign of the difference (LLVM turns a
    // plain comparison back into a branch).
    let keep = (((r & 0xFFFF_FFFF) as i64 - s.thresh as i64) >> 63) as u32;
    slot ^ ((slot ^ s.alias) & !keep)
}

/// `if mask is all ones { a } else { b }` (`mask` all ones or 0) without a branch.
#[inline(always)]
pub(crate) fn pick_u32(mask: u64, a: u32, b: u32) -> u32 {
    b ^ ((a ^ b) & mask as u32)
}

/// `if mask is all ones { a } else { b }` (`mask` all ones or 0) without a branch (bitwise, so
/// NaN payloads survive).
#[inline(always)]
pub(crate) fn pick_f64(mask: u64, a: f64, b: f64) -> f64 {
    let (a, b) = (a.to_bits(), b.to_bits());
    f64::from_bits(b ^ ((a ^ b) & mask))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mogt_mdp::seed::rng_from_seed;
    use rand::RngCore;

    /// The exact probability of each outcome implied by the table.
    fn implied(slots: &[AliasSlot], t: AliasRef, n: usize) -> Vec<f64> {
        let k = 1usize << (32 - t.shift);
        let mut p = vec![0.0; n.max(k)];
        for i in 0..k {
            let s = slots[t.offset as usize + i];
            let keep = s.thresh as f64 / ONE as f64;
            p[i] += keep / k as f64;
            p[s.alias as usize] += (1.0 - keep) / k as f64;
        }
        p
    }

    #[test]
    fn tables_reproduce_the_pmf_exactly_up_to_quantisation() {
        let cases: [&[f64]; 5] = [
            &[1.0],
            &[0.06, 0.16, 0.16, 0.42, 0.20],
            &[0.0, 0.0, 1.0],
            &[0.5, 0.0, 0.5],
            &[0.1, 0.2, 0.3, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        for probs in cases {
            let mut slots = Vec::new();
            let t = build(probs, &mut slots);
            let p = implied(&slots, t, probs.len());
            for (i, &want) in probs.iter().enumerate() {
                assert!(
                    (p[i] - want).abs() < 1e-9,
                    "{probs:?}: outcome {i} {} vs {want}",
                    p[i]
                );
                if want == 0.0 {
                    assert_eq!(p[i], 0.0, "{probs:?}: impossible outcome {i} has mass");
                }
            }
            assert!(
                p[probs.len()..].iter().all(|&x| x == 0.0),
                "padding has mass"
            );
        }
    }

    #[test]
    fn sampling_frequencies_match() {
        let probs = [0.06, 0.16, 0.16, 0.42, 0.20];
        let mut slots = vec![
            AliasSlot {
                thresh: 0,
                alias: 0
            };
            3
        ]; // non-zero offset
        let t = build(&probs, &mut slots);
        let mut rng = rng_from_seed(1);
        let mut counts = [0u32; 8];
        let draws = 200_000;
        for _ in 0..draws {
            counts[sample(&slots, t, rng.next_u64()) as usize] += 1;
        }
        for (i, &p) in probs.iter().enumerate() {
            let f = f64::from(counts[i]) / f64::from(draws);
            // 5 standard errors.
            assert!(
                (f - p).abs() < 5.0 * (p * (1.0 - p) / f64::from(draws)).sqrt(),
                "{i}: {f} vs {p}"
            );
        }
        assert_eq!(counts[5..].iter().sum::<u32>(), 0);
    }
}
