//! Spaces: the sets observations and actions live in (Gymnasium's `Box`, `Discrete`,
//! `MultiDiscrete`, `Dict`), with sampling from a caller's RNG and membership tests.
//!
//! Every space also has a *flat* f32 layout, used for observation buffers: a `Box` is its
//! elements in row-major order, a `Discrete` is one element holding the integer value, a
//! `MultiDiscrete` one element per component, a `Dict` the concatenation of its entries in
//! their (insertion) order. This is not Gymnasium's one-hot `flatten`; the envs of this crate
//! only use `Box` observation spaces, so Python sees exactly the Box layout.

use rand::{Rng as _, RngCore};
use serde::{Serialize, Serializer};

use super::error::{EnvError, EnvResult};

/// A set of values with a flat f32 layout.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Space {
    /// A box of f32 values with per-element bounds.
    Box(BoxSpace),
    /// The integers `start .. start + n`.
    Discrete(Discrete),
    /// A vector of independent discrete components `0 .. nvec[i]`.
    MultiDiscrete(MultiDiscrete),
    /// Named sub-spaces in a fixed order.
    Dict(DictSpace),
}

/// An element of a [`Space`], as `sample` returns and `contains` checks it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SpaceValue {
    /// An element of a [`BoxSpace`] (row-major).
    Box(Vec<f32>),
    /// An element of a [`Discrete`] space.
    Discrete(i64),
    /// An element of a [`MultiDiscrete`] space.
    MultiDiscrete(Vec<i64>),
    /// An element of a [`DictSpace`], entries in the space's order.
    Dict(Vec<(String, SpaceValue)>),
}

/// A box of f32 values, each within `[low[i], high[i]]` (bounds may be infinite).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoxSpace {
    #[serde(serialize_with = "ser_bounds")]
    low: Vec<f32>,
    #[serde(serialize_with = "ser_bounds")]
    high: Vec<f32>,
    shape: Vec<usize>,
}

/// The integers `start .. start + n` (Gymnasium's `Discrete(n, start)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Discrete {
    n: u64,
    start: i64,
}

/// Independent discrete components, component `i` in `0 .. nvec[i]`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct MultiDiscrete {
    nvec: Vec<u64>,
}

/// Named sub-spaces; order is the insertion order and defines the flat layout.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DictSpace {
    entries: Vec<(String, Space)>,
}

/// Infinite bounds are written as the strings "inf" / "-inf" (JSON has no infinity).
fn ser_bounds<S: Serializer>(v: &[f32], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for &x in v {
        if x.is_finite() {
            seq.serialize_element(&f64::from(x))?;
        } else if x > 0.0 {
            seq.serialize_element("inf")?;
        } else {
            seq.serialize_element("-inf")?;
        }
    }
    seq.end()
}

/// A uniform f64 in [0, 1) from 53 random bits.
#[inline]
fn unit_f64(rng: &mut dyn RngCore) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// One element of a box coordinate, following Gymnasium's rule for (semi-)infinite bounds:
/// uniform if bounded, shifted exponential if half-bounded, standard normal if unbounded.
fn sample_bounded(rng: &mut dyn RngCore, low: f32, high: f32) -> f32 {
    let (lo, hi) = (f64::from(low), f64::from(high));
    let x = match (low.is_finite(), high.is_finite()) {
        (true, true) => lo + (hi - lo) * unit_f64(rng),
        (true, false) => lo - (1.0 - unit_f64(rng)).ln(),
        (false, true) => hi + (1.0 - unit_f64(rng)).ln(),
        (false, false) => {
            // Box-Muller; 1 - u keeps the logarithm finite.
            let u1 = 1.0 - unit_f64(rng);
            let u2 = unit_f64(rng);
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    };
    // Rounding to f32 may step just outside a finite bound.
    (x as f32).clamp(low, high)
}

impl BoxSpace {
    /// A box with the given per-element bounds and shape (product of `shape` = bounds length).
    pub fn new(low: Vec<f32>, high: Vec<f32>, shape: Vec<usize>) -> EnvResult<Self> {
        let size: usize = shape.iter().product();
        if low.len() != size || high.len() != size {
            return Err(EnvError::InvalidSpace {
                reason: format!(
                    "shape {shape:?} has {size} elements but low has {} and high {}",
                    low.len(),
                    high.len()
                ),
            });
        }
        for (i, (&l, &h)) in low.iter().zip(&high).enumerate() {
            if l.is_nan() || h.is_nan() || l > h || l == f32::INFINITY || h == f32::NEG_INFINITY {
                return Err(EnvError::InvalidSpace {
                    reason: format!("element {i}: low {l} and high {h} are not a valid interval"),
                });
            }
        }
        Ok(Self { low, high, shape })
    }

    /// A 1-D box of `dim` elements, all within `[low, high]`.
    pub fn uniform(dim: usize, low: f32, high: f32) -> EnvResult<Self> {
        Self::new(vec![low; dim], vec![high; dim], vec![dim])
    }

    /// Lower bounds (row-major).
    #[must_use]
    pub fn low(&self) -> &[f32] {
        &self.low
    }

    /// Upper bounds (row-major).
    #[must_use]
    pub fn high(&self) -> &[f32] {
        &self.high
    }

    /// The shape.
    #[must_use]
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Number of elements.
    #[must_use]
    pub fn size(&self) -> usize {
        self.low.len()
    }

    /// Whether `x` has the right length, no NaN, and every element within its bounds.
    #[must_use]
    pub fn contains(&self, x: &[f32]) -> bool {
        x.len() == self.low.len()
            && x.iter()
                .zip(self.low.iter().zip(&self.high))
                .all(|(&v, (&l, &h))| v >= l && v <= h)
    }

    /// Writes a sample into `out` (length = `size()`).
    pub fn sample_into(&self, rng: &mut dyn RngCore, out: &mut [f32]) {
        for ((o, &l), &h) in out.iter_mut().zip(&self.low).zip(&self.high) {
            *o = sample_bounded(rng, l, h);
        }
    }
}

impl Discrete {
    /// The integers `0 .. n` (`n` >= 1).
    pub fn new(n: u64) -> EnvResult<Self> {
        Self::with_start(n, 0)
    }

    /// The integers `start .. start + n` (`n` >= 1).
    pub fn with_start(n: u64, start: i64) -> EnvResult<Self> {
        if n == 0 || i64::try_from(n).is_err() || start.checked_add_unsigned(n).is_none() {
            return Err(EnvError::InvalidSpace {
                reason: format!("Discrete(n={n}, start={start}) needs 1 <= n and start + n in i64"),
            });
        }
        Ok(Self { n, start })
    }

    /// Number of elements.
    #[must_use]
    pub fn n(&self) -> u64 {
        self.n
    }

    /// Smallest element.
    #[must_use]
    pub fn start(&self) -> i64 {
        self.start
    }

    /// Whether `a` is an element.
    #[inline]
    #[must_use]
    pub fn contains(&self, a: i64) -> bool {
        a >= self.start && ((a - self.start) as u64) < self.n
    }

    /// A uniform sample.
    pub fn sample(&self, rng: &mut dyn RngCore) -> i64 {
        // `with_start` guarantees start + n fits in i64.
        self.start + rng.random_range(0..self.n) as i64
    }
}

impl MultiDiscrete {
    /// Components `0 .. nvec[i]`, each `nvec[i]` >= 1.
    pub fn new(nvec: Vec<u64>) -> EnvResult<Self> {
        if nvec.is_empty() || nvec.iter().any(|&n| n == 0 || i64::try_from(n).is_err()) {
            return Err(EnvError::InvalidSpace {
                reason: format!("MultiDiscrete({nvec:?}) needs at least one component, each >= 1"),
            });
        }
        Ok(Self { nvec })
    }

    /// Number of choices per component.
    #[must_use]
    pub fn nvec(&self) -> &[u64] {
        &self.nvec
    }

    /// Whether `a` has one in-range value per component.
    #[must_use]
    pub fn contains(&self, a: &[i64]) -> bool {
        a.len() == self.nvec.len()
            && a.iter()
                .zip(&self.nvec)
                .all(|(&v, &n)| v >= 0 && (v as u64) < n)
    }

    /// A uniform sample, written into `out` (length = number of components).
    pub fn sample_into(&self, rng: &mut dyn RngCore, out: &mut [i64]) {
        for (o, &n) in out.iter_mut().zip(&self.nvec) {
            *o = rng.random_range(0..n) as i64;
        }
    }
}

impl DictSpace {
    /// A dict space; keys must be unique.
    pub fn new(entries: Vec<(String, Space)>) -> EnvResult<Self> {
        for (i, (k, _)) in entries.iter().enumerate() {
            if entries[..i].iter().any(|(k2, _)| k2 == k) {
                return Err(EnvError::InvalidSpace {
                    reason: format!("duplicate Dict key `{k}`"),
                });
            }
        }
        Ok(Self { entries })
    }

    /// The entries in order.
    #[must_use]
    pub fn entries(&self) -> &[(String, Space)] {
        &self.entries
    }

    /// The sub-space named `key`.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&Space> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, s)| s)
    }
}

impl Space {
    /// Length of the flat f32 layout (see the module docs).
    #[must_use]
    pub fn flat_dim(&self) -> usize {
        match self {
            Space::Box(b) => b.size(),
            Space::Discrete(_) => 1,
            Space::MultiDiscrete(m) => m.nvec.len(),
            Space::Dict(d) => d.entries.iter().map(|(_, s)| s.flat_dim()).sum(),
        }
    }

    /// A sample drawn from `rng` (uniform over bounded boxes and all discrete spaces).
    pub fn sample(&self, rng: &mut dyn RngCore) -> SpaceValue {
        match self {
            Space::Box(b) => {
                let mut v = vec![0.0; b.size()];
                b.sample_into(rng, &mut v);
                SpaceValue::Box(v)
            }
            Space::Discrete(d) => SpaceValue::Discrete(d.sample(rng)),
            Space::MultiDiscrete(m) => {
                let mut v = vec![0; m.nvec.len()];
                m.sample_into(rng, &mut v);
                SpaceValue::MultiDiscrete(v)
            }
            Space::Dict(d) => SpaceValue::Dict(
                d.entries
                    .iter()
                    .map(|(k, s)| (k.clone(), s.sample(rng)))
                    .collect(),
            ),
        }
    }

    /// Whether `value` is an element of this space.
    #[must_use]
    pub fn contains(&self, value: &SpaceValue) -> bool {
        match (self, value) {
            (Space::Box(b), SpaceValue::Box(v)) => b.contains(v),
            (Space::Discrete(d), SpaceValue::Discrete(a)) => d.contains(*a),
            (Space::MultiDiscrete(m), SpaceValue::MultiDiscrete(a)) => m.contains(a),
            (Space::Dict(d), SpaceValue::Dict(v)) => {
                v.len() == d.entries.len()
                    && d.entries
                        .iter()
                        .zip(v)
                        .all(|((k, s), (k2, x))| k == k2 && s.contains(x))
            }
            _ => false,
        }
    }

    /// Whether the flat f32 vector `x` encodes an element (discrete entries must be integers).
    #[must_use]
    pub fn contains_flat(&self, x: &[f32]) -> bool {
        if x.len() != self.flat_dim() {
            return false;
        }
        match self {
            Space::Box(b) => b.contains(x),
            Space::Discrete(d) => {
                x[0].fract() == 0.0 && x[0].abs() < 9.0e15 && d.contains(x[0] as i64)
            }
            Space::MultiDiscrete(m) => x
                .iter()
                .zip(&m.nvec)
                .all(|(&v, &n)| v.fract() == 0.0 && v >= 0.0 && (v as f64) < n as f64),
            Space::Dict(d) => {
                let mut off = 0;
                d.entries.iter().all(|(_, s)| {
                    let k = s.flat_dim();
                    let ok = s.contains_flat(&x[off..off + k]);
                    off += k;
                    ok
                })
            }
        }
    }

    /// Writes a sample in the flat layout into `out` (length = `flat_dim()`).
    pub fn sample_flat_into(&self, rng: &mut dyn RngCore, out: &mut [f32]) {
        match self {
            Space::Box(b) => b.sample_into(rng, out),
            Space::Discrete(d) => {
                if let Some(o) = out.first_mut() {
                    *o = d.sample(rng) as f32;
                }
            }
            Space::MultiDiscrete(m) => {
                for (o, &n) in out.iter_mut().zip(&m.nvec) {
                    *o = rng.random_range(0..n) as f32;
                }
            }
            Space::Dict(d) => {
                let mut off = 0;
                for (_, s) in &d.entries {
                    let k = s.flat_dim();
                    s.sample_flat_into(rng, &mut out[off..off + k]);
                    off += k;
                }
            }
        }
    }

    /// The box inside, if this is a `Box` space.
    #[must_use]
    pub fn as_box(&self) -> Option<&BoxSpace> {
        match self {
            Space::Box(b) => Some(b),
            _ => None,
        }
    }

    /// The discrete space inside, if this is a `Discrete` space.
    #[must_use]
    pub fn as_discrete(&self) -> Option<&Discrete> {
        match self {
            Space::Discrete(d) => Some(d),
            _ => None,
        }
    }

    /// The space as JSON (infinite bounds as "inf" / "-inf"), for bindings that rebuild it.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mogt_mdp::seed::rng_from_seed;

    #[test]
    fn box_rejects_bad_bounds_and_checks_membership() {
        assert!(BoxSpace::new(vec![1.0], vec![0.0], vec![1]).is_err());
        assert!(BoxSpace::new(vec![0.0; 2], vec![1.0; 2], vec![3]).is_err());
        assert!(BoxSpace::new(vec![f32::NAN], vec![1.0], vec![1]).is_err());
        let b = BoxSpace::uniform(2, -1.0, 1.0).unwrap();
        assert!(b.contains(&[0.0, 1.0]));
        assert!(!b.contains(&[0.0, 1.5]));
        assert!(!b.contains(&[f32::NAN, 0.0]));
        assert!(!b.contains(&[0.0]));
    }

    #[test]
    fn samples_are_members_and_reproducible() {
        let spaces = [
            Space::Box(
                BoxSpace::new(
                    vec![-1.0, 0.0, f32::NEG_INFINITY, f32::NEG_INFINITY],
                    vec![1.0, f32::INFINITY, 0.0, f32::INFINITY],
                    vec![2, 2],
                )
                .unwrap(),
            ),
            Space::Discrete(Discrete::with_start(5, -2).unwrap()),
            Space::MultiDiscrete(MultiDiscrete::new(vec![2, 3, 7]).unwrap()),
        ];
        let dict = Space::Dict(
            DictSpace::new(
                spaces
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (format!("k{i}"), s.clone()))
                    .collect(),
            )
            .unwrap(),
        );
        let mut rng = rng_from_seed(3);
        let mut rng2 = rng_from_seed(3);
        for s in spaces.iter().chain([&dict]) {
            for _ in 0..200 {
                let v = s.sample(&mut rng);
                assert!(s.contains(&v), "{s:?} does not contain {v:?}");
                assert_eq!(v, s.sample(&mut rng2));
                let mut flat = vec![0.0; s.flat_dim()];
                s.sample_flat_into(&mut rng, &mut flat);
                s.sample_flat_into(&mut rng2, &mut vec![0.0; s.flat_dim()]);
                assert!(s.contains_flat(&flat), "{s:?} flat {flat:?}");
            }
        }
        assert_eq!(dict.flat_dim(), 4 + 1 + 3);
    }

    #[test]
    fn discrete_and_multidiscrete_bounds() {
        let d = Discrete::with_start(3, 1).unwrap();
        assert!(d.contains(1) && d.contains(3) && !d.contains(0) && !d.contains(4));
        assert!(Discrete::new(0).is_err());
        let m = MultiDiscrete::new(vec![2, 2]).unwrap();
        assert!(
            m.contains(&[1, 0])
                && !m.contains(&[2, 0])
                && !m.contains(&[0])
                && !m.contains(&[-1, 0])
        );
        let s = Space::Discrete(d);
        assert!(
            s.contains_flat(&[2.0]) && !s.contains_flat(&[2.5]) && !s.contains_flat(&[f32::NAN])
        );
        assert!(!s.contains(&SpaceValue::Box(vec![2.0])));
    }

    #[test]
    fn dict_rejects_duplicates_and_serialises_infinity() {
        let b = Space::Box(BoxSpace::uniform(1, 0.0, f32::INFINITY).unwrap());
        assert!(DictSpace::new(vec![("a".into(), b.clone()), ("a".into(), b.clone())]).is_err());
        let j = b.to_json();
        assert_eq!(j["type"], "box");
        assert_eq!(j["high"][0], "inf");
        assert_eq!(j["low"][0], 0.0);
    }
}
