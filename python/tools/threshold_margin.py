"""Thresholds chosen on validation with a margin for the test split's recall.

For each of the five counterfactual-label models: the rule `mogt train` uses (the highest
validation precision whose recall is >= 0.5) beside one that asks the validation recall's
one-sided 95 % bound (trial bootstrap, 500 draws) to be >= 0.5, each scored on the test split
(benchmarks/RESULTS.md, "Estimators: the remaining Table II and transfer gaps").

Usage: python threshold_margin.py DATA_DIR PROBS.npy
(PROBS.npy: `cargo run --release -p mogt-estimators --example predict -- DATA MODELS PROBS.npy`.)
"""

import sys

import numpy as np

NAMES = ["non_zero", "one", "two", "three", "at_least_two"]
PAPER_SIM = [0.951, 0.8597, 0.6718, 0.4095, 0.7897]
VAL, TEST, UNLABELLED = 1, 2, 255


def target(y: np.ndarray, i: int) -> np.ndarray:
    return [y > 0, y == 1, y == 2, y == 3, y >= 2][i]


def choose(p: np.ndarray, y: np.ndarray, floor: float) -> float:
    """The threshold of highest precision (then recall) whose recall is >= floor."""
    order = np.argsort(-p, kind="stable")
    ps, ys = p[order], y[order]
    tp, fp = np.cumsum(ys), np.cumsum(~ys)
    recall, precision = tp / ys.sum(), tp / (tp + fp)
    run_end = np.r_[ps[1:] != ps[:-1], True]
    ok = np.where(run_end & (recall >= floor))[0]
    best = ok[np.lexsort((-recall[ok], -precision[ok]))[0]]
    return float(ps[best])


def score(p: np.ndarray, y: np.ndarray, t: float) -> tuple[float, float]:
    called = p >= t
    return (float(y[called].mean()) if called.any() else 0.0), float(called[y].mean())


def recall_se(p, y, trial, t, rng, draws=500) -> float:
    """Standard deviation of the recall at t over trial-bootstrap resamples."""
    _, inv = np.unique(trial, return_inverse=True)
    hits = np.bincount(inv, weights=y & (p >= t))
    positives = np.bincount(inv, weights=y)
    n = len(hits)
    samples = []
    for _ in range(draws):
        s = rng.integers(0, n, n)
        samples.append(hits[s].sum() / max(positives[s].sum(), 1.0))
    return float(np.std(samples))


def main() -> None:
    data, probs = sys.argv[1:3]
    split = np.load(f"{data}/split.npy")
    trial = np.load(f"{data}/trial.npy")
    labels = np.load(f"{data}/label_counterfactual.npy")
    p_all = np.load(probs)
    labelled = labels != UNLABELLED
    rng = np.random.default_rng(0)
    val, test = labelled & (split == VAL), labelled & (split == TEST)
    for i, name in enumerate(NAMES):
        pv, yv = p_all[val, i], target(labels[val], i)
        pt, yt = p_all[test, i], target(labels[test], i)
        now = choose(pv, yv, 0.5)
        floor = 0.5 + 1.645 * recall_se(pv, yv, trial[val], now, rng)
        margin = choose(pv, yv, floor)
        (p0, r0), (p1, r1) = score(pt, yt, now), score(pt, yt, margin)
        print(
            f"{name:13s} floor {floor:.3f} | floor 0.5: test {p0:6.1%} recall {r0:.3f}"
            f" | with margin: {p1:6.1%} recall {r1:.3f} | paper {PAPER_SIM[i]:.2%}"
        )


if __name__ == "__main__":
    main()
