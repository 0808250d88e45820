"""BEPG's lifts inside Algorithm 1 episodes of the naive policy, under `routine_end` and under
the voting rule: spheres held per lift by objects left, re-grasps, and per-action totals.

The measurement behind docs/reproduce.md "Why the model expects more lifts than physics
measures". Needs the wheel (`pip install` of python/) and a reproduce run's outputs:

    python python/tools/in_episode_bepg.py RUN_DIR end 200
    python python/tools/in_episode_bepg.py RUN_DIR vote 200

RUN_DIR is a `mogt reproduce --out` directory (its `transitions/mdp_grasps.json` and
`train/models_counterfactual`). Episodes are seeded 1000, 1001, ...
"""

import collections
import sys

import gymnasium as gym

import mogt  # noqa: F401  (registers mogt/Transfer-v0)


def main() -> None:
    run, variant, eps = sys.argv[1], sys.argv[2], int(sys.argv[3])
    models = f"{run}/train/models_counterfactual"
    vote = {"kind": "voting", "models": models, "target": "by_role", "consecutive": 3,
            "max_regrasps": 2, "regrasp": "relocate", "vote_from": "routine_end"}
    rules = {"end": {"kind": "routine_end"}, "vote": vote}
    env = gym.make("mogt/Transfer-v0", lift_rule=rules[variant],
                   physics={"grasps_path": f"{run}/transitions/mdp_grasps.json"})
    rows, lifts, transfers = [], [], []
    for s in range(eps):
        obs, _ = env.reset(seed=1000 + s)
        done, info = False, {}
        while not done:
            remaining = int(obs[1] - obs[0])
            action = 0 if remaining >= 4 else remaining  # the naive policy by roles
            left = int(obs[2])
            obs, _, term, trunc, info = env.step(action)
            rows.append((action, left, info["lifted"], info["regrasps"]))
            done = term or trunc
        lifts.append(info["lifts"])
        transfers.append(info["transfers"])
    print(f"{variant}: {eps} episodes, lifts {sum(lifts) / eps:.2f}, "
          f"transfers {sum(transfers) / eps:.2f}")
    for lo, hi in [(28, 30), (23, 27), (18, 22)]:
        b = [r for r in rows if r[0] == 0 and lo <= r[1] <= hi]
        if not b:
            continue
        held = collections.Counter(int(r[2]) for r in b)
        pmf = [round(held[k] / len(b), 2) for k in range(6)]
        regrasps = dict(collections.Counter(int(r[3]) for r in b))
        print(f"  BEPG at {lo}-{hi} left: {len(b)} lifts, mean held "
              f"{sum(r[2] for r in b) / len(b):.2f}, pmf {pmf}, re-grasps {regrasps}")
    for a in range(4):
        b = [r for r in rows if r[0] == a]
        if b:
            print(f"  action {a}: {len(b) / eps:.2f} lifts per episode, mean held "
                  f"{sum(r[2] for r in b) / len(b):.2f}, re-grasps per lift "
                  f"{sum(r[3] for r in b) / len(b):.2f}")


if __name__ == "__main__":
    main()
