"""Shared fixtures: the `daf` CLI binary the results are compared with, and data files."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


def _binary() -> Path:
    env = os.environ.get("DAF_BIN")
    p = Path(env) if env else REPO / "target" / "release" / "daf"
    if not p.is_file():
        # Not a skip: the comparison with the CLI is what these tests are for.
        raise RuntimeError(
            f"no daf binary at {p}: run `cargo build --release` first (or set DAF_BIN)"
        )
    return p


@pytest.fixture(scope="session")
def cli():
    """Run the CLI: `cli("fit", "--input", …)` → its stdout; a failure fails the test."""
    exe = _binary()

    def run(*args, check=True):
        r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"daf {' '.join(map(str, args))}: exit {r.returncode}: {r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    return lambda *args: json.loads(cli(*args, "--json").stdout)


def write_column(path: Path, values, name="x") -> Path:
    """A one-column CSV with every value written exactly (repr round-trips a float)."""
    path.write_text(name + "\n" + "".join(repr(float(v)) + "\n" for v in values))
    return path


@pytest.fixture(scope="session")
def sample200():
    """200 values of 1 + Gamma(2, 0.05): a DAF-like sample with a light upper tail."""
    return 1.0 + np.random.default_rng(7).gamma(2.0, 0.05, size=200)


@pytest.fixture(scope="session")
def portpirie():
    """Coles (2001) §3.4.1: 65 annual maximum sea levels (m), Port Pirie, 1923–1987."""
    p = REPO / "crates" / "evt" / "tests" / "data" / "portpirie.csv"
    return p, np.loadtxt(p, delimiter=",", skiprows=1, usecols=1)


def col(table, name):
    """A column of a DataFrame or of a dict of arrays, as a numpy array."""
    return np.asarray(table[name])
