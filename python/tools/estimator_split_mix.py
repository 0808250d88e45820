"""Per split and grasp type of a dataset's synergy trials: trials, positive rows and one model's
precision at its threshold, to see how much of a validation / test gap the trial sample explains.

Usage: python estimator_split_mix.py DATA_DIR PROBS.npy MODELS_DIR MODEL
(PROBS.npy: `cargo run --release -p mogt-estimators --example predict -- DATA MODELS PROBS.npy`;
MODEL: non_zero, one, two, three or at_least_two; counterfactual labels.)
"""

import json
import sys

import numpy as np

NAMES = ["non_zero", "one", "two", "three", "at_least_two"]
SYNERGY_ID_BASE = 1_000_000


def target(y: np.ndarray, i: int) -> np.ndarray:
    return [y > 0, y == 1, y == 2, y == 3, y >= 2][i]


def main() -> None:
    data, probs, models, model = sys.argv[1:5]
    i = NAMES.index(model)
    split = np.load(f"{data}/split.npy")
    pid = np.load(f"{data}/pregrasp_id.npy").astype(np.int64)
    trial = np.load(f"{data}/trial.npy")
    y = np.load(f"{data}/label_counterfactual.npy")
    p = np.load(probs)[:, i]
    th = json.load(open(f"{models}/models.json"))["models"][model]["threshold"]
    labelled = y != 255
    for code, name in [(1, "val"), (2, "test")]:
        rows = labelled & (split == code)
        print(f"{name}: {len(np.unique(trial[rows]))} trials, threshold {th:.4f}")
        for g in np.unique(pid[rows]):
            q = rows & (pid == g)
            flagged = p[q] >= th
            hit = target(y[q], i)
            prec = f"{hit[flagged].mean():.2f}" if flagged.any() else "-"
            print(
                f"  type {g - SYNERGY_ID_BASE if g >= SYNERGY_ID_BASE else g}: "
                f"{len(np.unique(trial[q]))} trials, {hit.sum()} positive rows, "
                f"{flagged.sum()} flagged, precision {prec}"
            )


if __name__ == "__main__":
    main()
