//! Generalised advantage estimation (Schulman et al. 2016) over a `[T x N]` rollout.

/// Advantages and returns of a rollout of `t_len` steps of `n` envs, row-major by step.
///
/// `done[t * n + i]` means env i's episode ended at step t (its next value is not
/// bootstrapped; a truncated episode's bootstrap is folded into its reward beforehand).
/// `last_values[i]` is the value of env i's observation after the last step.
/// Writes `adv` and `ret` (= adv + values).
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    done: &[bool],
    last_values: &[f32],
    n: usize,
    gamma: f32,
    lambda: f32,
    adv: &mut [f32],
    ret: &mut [f32],
) {
    let t_len = rewards.len() / n.max(1);
    for i in 0..n {
        let mut next_adv = 0.0f32;
        let mut next_value = last_values[i];
        for t in (0..t_len).rev() {
            let k = t * n + i;
            let live = if done[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + gamma * next_value * live - values[k];
            next_adv = delta + gamma * lambda * live * next_adv;
            adv[k] = next_adv;
            ret[k] = next_adv + values[k];
            next_value = values[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_hand_computed_case() {
        // One env, 3 steps, episode ends at step 1; gamma 0.5, lambda 0.5.
        // values 1, 2, 3; rewards 1, 1, 1; last value 4.
        // t=2: delta = 1 + 0.5*4 - 3 = 0;       A2 = 0
        // t=1: done -> delta = 1 - 2 = -1;      A1 = -1
        // t=0: delta = 1 + 0.5*2 - 1 = 1;       A0 = 1 + 0.25*(-1) = 0.75
        let (r, v, d) = ([1.0, 1.0, 1.0], [1.0, 2.0, 3.0], [false, true, false]);
        let (mut adv, mut ret) = ([0.0; 3], [0.0; 3]);
        gae(&r, &v, &d, &[4.0], 1, 0.5, 0.5, &mut adv, &mut ret);
        assert_eq!(adv, [0.75, -1.0, 0.0]);
        assert_eq!(ret, [1.75, 1.0, 3.0]);
    }

    #[test]
    fn envs_are_independent_columns() {
        // Two envs interleaved by step: env 0 as above, env 1 all zeros.
        let r = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        let v = [1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
        let d = [false, false, true, false, false, false];
        let (mut adv, mut ret) = ([0.0; 6], [0.0; 6]);
        gae(&r, &v, &d, &[4.0, 0.0], 2, 0.5, 0.5, &mut adv, &mut ret);
        assert_eq!([adv[0], adv[2], adv[4]], [0.75, -1.0, 0.0]);
        assert_eq!([adv[1], adv[3], adv[5]], [0.0; 3]);
        assert_eq!(ret[0], 1.75);
    }
}
