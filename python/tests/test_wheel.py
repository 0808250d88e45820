"""The installed wheel: a stripped extension, and typing that mypy --strict accepts."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import typing
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from numpy.typing import NDArray

import mogt
from mogt import _mogt
from conftest import MODEL_ID


def test_extension_is_built_without_debug_info() -> None:
    so = Path(_mogt.__file__)
    size_mb = so.stat().st_size / 1e6
    # About 16 MB stripped (a 6 MB wheel) since the select and reproduce stages are in it (the
    # estimators' training, the charts and their embedded font: 11 MB before); with debug info
    # it was 36 MB already without them.
    assert size_mb < 20, f"{so.name} is {size_mb:.1f} MB: built with debug info?"
    assert ".debug_line" not in _elf_section_names(so.read_bytes())


def _elf_section_names(data: bytes) -> set[str]:
    """Section names of a 64-bit little-endian ELF file (what `readelf -S` lists)."""
    import struct

    assert data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    def header(i: int) -> tuple[int, int, int]:
        base = shoff + i * shentsize
        name = struct.unpack_from("<I", data, base)[0]
        offset, size = struct.unpack_from("<QQ", data, base + 0x18)
        return name, offset, size
    _, str_off, str_size = header(shstrndx)
    table = data[str_off : str_off + str_size]
    names = set()
    for i in range(shnum):
        start = header(i)[0]
        names.add(table[start : table.index(b"\0", start)].decode())
    return names


def test_env_classes_carry_their_observation_and_action_types() -> None:
    base = next(b for b in mogt.MogtEnv.__orig_bases__ if typing.get_origin(b) is gym.Env)
    assert typing.get_args(base)[0] == NDArray[np.float32]
    cls = type(gym.make(MODEL_ID).unwrapped)
    generic = next(b for b in cls.__orig_bases__ if typing.get_origin(b) is mogt.MogtEnv)
    assert typing.get_args(generic) == (int,)


# In the venv, so later runs are incremental (the first takes about a minute on 2 cores).
MYPY_CACHE = str(Path(sys.prefix) / ".mypy_cache")


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="mypy is not installed")
def test_mypy_strict_accepts_the_package(tmp_path: Path) -> None:
    # From an empty directory: mypy checks the installed package (py.typed, stubs included).
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--cache-dir", MYPY_CACHE, "-p", "mogt"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stdout + r.stderr
