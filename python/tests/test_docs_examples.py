"""Runs the examples of the library pages (docs/sb3.md, cleanrl.md, rllib.md, ray.md): every
```python block after a `<!-- docs-example: needs=a,b -->` marker, in a fresh interpreter in
an empty directory. A page whose modules are missing is skipped with the reason."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
MARKER = re.compile(r"<!-- docs-example(?::\s*needs=([^>]*?))?\s*-->\s*```python\n(.*?)```", re.S)
PAGES = ["sb3.md", "cleanrl.md", "rllib.md", "ray.md"]


def examples() -> list[tuple[str, list[str], str]]:
    found = []
    for page in PAGES:
        for i, m in enumerate(MARKER.finditer((DOCS / page).read_text())):
            needs = [n.strip() for n in (m.group(1) or "").split(",") if n.strip()]
            found.append((f"{page}#{i}", needs, m.group(2)))
    return found


def test_every_page_has_an_example() -> None:
    pages = {name.split("#")[0] for name, _, _ in examples()}
    assert pages == set(PAGES)


def _module_missing(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is None
    except ModuleNotFoundError:
        return True


@pytest.mark.parametrize("name,needs,code", examples(), ids=[e[0] for e in examples()])
def test_docs_example_runs(name: str, needs: list[str], code: str, tmp_path: Path) -> None:
    modules = [n for n in needs if n != "cluster"]
    missing = [m for m in modules if _module_missing(m)]
    if missing:
        pytest.skip(f"{name} needs {', '.join(missing)} (scripts/test-ecosystem.sh installs them)")
    env = dict(os.environ)
    cluster = None
    if "cluster" in needs:
        from ray.cluster_utils import Cluster

        # The page's `ray start --head` / `--address` machines, as two local nodes.
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
        cluster.add_node(num_cpus=1)
        env["RAY_ADDRESS"] = cluster.address
    try:
        r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=900)
    finally:
        if cluster is not None:
            cluster.shutdown()
    assert r.returncode == 0, f"{name} failed:\n{r.stdout[-3000:]}\n{r.stderr[-5000:]}"
