"""How much a plain MLP can read from a dataset's counterfactual rows: an upper-bound probe for
the burn estimators (docs/estimators.md, "The squeeze"). Trains one torch MLP (two hidden
layers, Adam 1e-3, positive-class weighting, early stopping on validation loss) for one model,
chooses the threshold of highest validation precision at recall >= 0.5 and prints the test
precision, recall and ranking AUC. Needs torch (`.venv-eco`), not the mogt package.

    python python/tools/probe_estimator_mlp.py runs/q/dataset/sim --model two [--hidden 256]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

POSITIVE = {
    "non_zero": lambda y: y > 0,
    "one": lambda y: y == 1,
    "two": lambda y: y == 2,
    "three": lambda y: y == 3,
    "at_least_two": lambda y: y >= 2,
}
NOT_MEASURED = 255


def auc(p: np.ndarray, t: np.ndarray) -> float:
    """Probability that a positive row scores above a negative one."""
    rank = np.empty(len(p))
    rank[np.argsort(p)] = np.arange(len(p))
    n1 = t.sum()
    n0 = len(t) - n1
    return float((rank[t].sum() - n1 * (n1 - 1) / 2) / (n1 * n0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="a `mogt dataset` directory with counterfactual labels")
    ap.add_argument("--model", choices=sorted(POSITIVE), default="two")
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    x = np.load(a.data / "features.npy")
    y = np.load(a.data / "label_counterfactual.npy")
    split = np.load(a.data / "split.npy")
    keep = y != NOT_MEASURED
    if not keep.any():
        raise SystemExit(f"{a.data}: no counterfactual labels (mogt dataset --labels counterfactual)")
    x, y, split = x[keep], y[keep], split[keep]
    train, val, test = (np.where(split == s)[0] for s in (0, 1, 2))
    mu, sd = x[train].mean(0), x[train].std(0) + 1e-6
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    t = POSITIVE[a.model](y)
    tt = torch.tensor(t, dtype=torch.float32)
    h = a.hidden
    net = torch.nn.Sequential(
        torch.nn.Linear(x.shape[1], h), torch.nn.ReLU(),
        torch.nn.Linear(h, h), torch.nn.ReLU(),
        torch.nn.Linear(h, 1),
    )
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    pos = t[train].mean()
    weight = torch.tensor((1 - pos) / pos)
    loss_of = torch.nn.functional.binary_cross_entropy_with_logits

    def probs(idx: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return torch.sigmoid(net(xt[idx])).squeeze(1).numpy()

    best_loss, best_state, best_epoch = float("inf"), None, -1
    for epoch in range(a.epochs):
        order = rng.permutation(train)
        for i in range(0, len(order), 256):
            b = order[i : i + 256]
            loss = loss_of(net(xt[b]).squeeze(1), tt[b], pos_weight=weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
        with torch.no_grad():
            v = loss_of(net(xt[val]).squeeze(1), tt[val], pos_weight=weight).item()
        if v < best_loss:
            best_loss, best_epoch = v, epoch
            best_state = {k: p.clone() for k, p in net.state_dict().items()}
    assert best_state is not None
    net.load_state_dict(best_state)
    pv, pt = probs(val), probs(test)
    threshold, best_p = None, -1.0
    for th in np.unique(np.round(pv, 5)):
        sel = pv >= th
        if sel[t[val]].mean() >= 0.5 and t[val][sel].mean() >= best_p:
            threshold, best_p = th, t[val][sel].mean()
    sel = pt >= threshold
    print(
        f"{a.model}: best epoch {best_epoch}, test precision {t[test][sel].mean():.3f}, "
        f"recall {sel[t[test]].mean():.3f}, AUC {auc(pt, t[test]):.3f}, "
        f"positives {t[test].mean():.3f} of {len(test)} test rows"
    )


if __name__ == "__main__":
    main()
