#!/usr/bin/env python3
"""Checks that the wheel build (maturin, python/ alone) resolves every shared dependency with the
same features as `cargo test --workspace`, so CI compiles the env stack once, not twice.

Run from the repository root: `python3 python/tools/check_feature_unification.py`. Exit status 1
lists the crates whose features differ; add them to python/Cargo.toml's unification block (and
to [workspace.dependencies]) with the features shown as "test-only".
"""

from __future__ import annotations

import re
import subprocess
import sys

LINE = re.compile(r"(\S+) (v\S+)(?: \(.*?\))?(?: \(\*\))? \[(.*)\]")


def features(args: list[str]) -> dict[tuple[str, str], set[str]]:
    out = subprocess.run(
        ["cargo", "tree", *args, "-f", "{p} [{f}]", "--prefix", "none", "--no-dedupe"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    found: dict[tuple[str, str], set[str]] = {}
    for line in out.splitlines():
        m = LINE.match(line.strip())
        if m:
            found.setdefault((m.group(1), m.group(2)), set()).update(
                f for f in m.group(3).split(",") if f
            )
    return found


def main() -> int:
    tests = features(["--workspace", "-e", "normal,build,dev"])
    wheel = features(["-p", "mogt-py", "-e", "normal,build"])
    differ = [(k, v) for k, v in sorted(wheel.items()) if tests.get(k, set()) != v]
    for (name, version), feats in differ:
        test_only = sorted(tests.get((name, version), set()) - feats)
        wheel_only = sorted(feats - tests.get((name, version), set()))
        print(f"{name} {version}: test-only {test_only}, wheel-only {wheel_only}")
    if differ:
        print(f"{len(differ)} crates differ: the wheel build recompiles them and their dependents")
        return 1
    print("feature unification: the wheel build reuses the test build's dependencies")
    return 0


if __name__ == "__main__":
    sys.exit(main())
