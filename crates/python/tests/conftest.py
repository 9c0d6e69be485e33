"""Shared fixtures: a random 2D cloud and the Rust reference operators for it.

The reference comes from the example ``reference_csr`` (crates/python/examples), which builds
the operators through the library's Rust API alone and writes their CSR arrays to files. Its
binary is ``$MSPH_REFERENCE_CSR`` when set (``.ci/run`` builds it); otherwise it is built here
with cargo.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def reference_binary() -> str:
    path = os.environ.get("MSPH_REFERENCE_CSR")
    if path:
        return path
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    subprocess.run(
        ["cargo", "build", "--release", "-p", "msph-python", "--example", "reference_csr"],
        cwd=ROOT,
        check=True,
    )
    return str(target / "release" / "examples" / "reference_csr")


@pytest.fixture(scope="session")
def positions() -> np.ndarray:
    """1500 uniformly random points in the unit square (fixed seed)."""
    return np.random.default_rng(20240611).random((1500, 2))


@pytest.fixture(scope="session")
def reference(tmp_path_factory, positions):
    """A reader of the Rust reference files: ``reference(stem, kind)``."""
    d = tmp_path_factory.mktemp("reference")
    positions.astype("<f8").tofile(d / "positions.bin")
    subprocess.run([reference_binary(), str(d), "2"], check=True)

    def read(stem: str, dtype: str = "<f8") -> np.ndarray:
        return np.fromfile(d / f"{stem}.bin", dtype=dtype)

    read.dir = d
    return read
