"""evt_params, roughness, crossing and run against `daf evt params`, `daf roughness`,
`daf pass` and `daf run`."""

import csv
import json
import tomllib

import numpy as np
import pytest

import daf
from conftest import REPO, col

YANG_YAU = REPO / "scenarios" / "pass-yang-yau.toml"


@pytest.mark.parametrize(
    "kind, kw, flags",
    [
        ("gpd", dict(threshold=1.2, sigma=0.05, xi=-0.1, rate=0.2),
         ["--threshold", "1.2", "--sigma", "0.05", "--xi", "-0.1", "--rate", "0.2"]),
        ("gpd", dict(threshold=1.0, sigma=0.1, xi=0.2, rate=0.05, per_period=1000.0, periods=[2, 500]),
         ["--threshold", "1", "--sigma", "0.1", "--xi", "0.2", "--rate", "0.05", "--per-period", "1000",
          "--periods", "2,500"]),
        ("gev", dict(mu=3.87, sigma=0.198, xi=-0.05), ["--mu", "3.87", "--sigma", "0.198", "--xi", "-0.05"]),
    ],
)
def test_evt_params_equal_cli(cli_json, kind, kw, flags):
    assert daf.evt_params(kind, **kw) == cli_json("evt", "params", kind, *flags)


def test_evt_params_closed_form():
    # u + σ/ξ((mλ)^ξ − 1) at T = 100, M = 1, λ = 0.2: mλ = 20.
    d = daf.evt_params("gpd", threshold=1.2, sigma=0.05, xi=-0.1, rate=0.2, periods=[100])
    assert d["return_levels"][0]["pot"] == pytest.approx(1.2 + 0.05 / -0.1 * (20 ** -0.1 - 1), rel=1e-15)
    assert d["upper_bound"] == pytest.approx(1.2 + 0.05 / 0.1, rel=1e-15)


def test_roughness_equals_cli_csv(tmp_path, cli):
    out = tmp_path / "p.csv"
    cli("roughness", "--class", "C", "--length", "50", "--dx", "0.1", "--seed", "9", "--tracks", "independent", "--out", out)
    rows = list(csv.DictReader(open(out)))
    p = daf.roughness("C", 50, dx=0.1, seed=9, tracks="independent")
    assert set(p) == {"x_m", "left_m", "right_m"}
    for k in p:
        assert isinstance(p[k], np.ndarray) and p[k].dtype == np.float64
        assert np.array_equal(p[k], [float(r[k]) for r in rows]), k


def _history_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float).T


def test_crossing_equals_cli_for_path_text_and_dict(tmp_path, cli):
    out = tmp_path / "pass"
    cli("pass", "--config", YANG_YAU, "--out", out)
    names, values = _history_csv(out / "history.csv")
    summary = json.loads((out / "summary.json").read_text())
    text = YANG_YAU.read_text()
    as_dict = tomllib.loads(text)
    for config in (YANG_YAU, str(YANG_YAU), text, as_dict):
        h, s = daf.crossing(config, summary=True)
        assert list(h.keys()) == names
        for k, v in zip(names, values):
            assert np.array_equal(col(h, k), v), k
        assert s == summary


def test_crossing_without_pandas_is_a_dict_of_arrays(monkeypatch):
    monkeypatch.setattr(daf._results, "_HAS_PANDAS", False)
    h = daf.crossing(YANG_YAU)
    assert isinstance(h, dict) and all(isinstance(v, np.ndarray) for v in h.values())
    # The static midspan deflection peaks at PL³/(48EI) (P = mg, g = 9.81 m/s²) when the load
    # is at midspan, a node of the 40-element beam and an instant of the 1 ms grid: exact.
    p, l, ei = 5750.0 * 9.81, 25.0, 2.87e9 * 2.9
    assert h["sta_m_0.500"].max() == pytest.approx(p * l**3 / (48 * ei), rel=1e-9)


SMALL = """
[study]
samples = 18
examples = 1
[traffic]
duration = 8.0
[fit]
threshold = "q0.3"
min_exceedances = 10
iterations = 3000
burn_in = 1000
"""


def test_run_equals_cli(tmp_path, cli):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    cli("run", "--config", cfg, "--out", tmp_path / "cli", "--jobs", "2")
    study = daf.run(cfg, out=tmp_path / "py", progress=False)
    for f in ("samples.csv", "fits.json", "scenario.toml", "report.md", "report.html"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    ref = json.loads((tmp_path / "cli" / "fits.json").read_text())["fits"]
    assert study.fits == ref
    assert any("fit" in f for f in ref)
    with open(tmp_path / "cli" / "samples.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(study.samples.keys()) == list(rows[0].keys())
    for k in ("daf", "daf_n", "d_max_m", "heaviest_gvw_kn"):
        assert np.array_equal(col(study.samples, k), [float(r[k]) for r in rows]), k
    assert list(col(study.samples, "class")) == [r["class"] for r in rows]
    m = json.loads((tmp_path / "cli" / "manifest.json").read_text())
    for k in ("scenario_hash", "seed", "classes", "samples_per_class", "samples_sha256", "fitted"):
        assert study.manifest[k] == m[k], k
    assert study.manifest == json.loads((tmp_path / "py" / "manifest.json").read_text())


def test_run_from_a_dict_without_out(monkeypatch):
    monkeypatch.setattr(daf._results, "_HAS_PANDAS", False)
    cfg = tomllib.loads(SMALL)
    cfg["study"]["samples"] = 4
    cfg["fit"]["min_exceedances"] = 3
    s = daf.run(cfg, seed=11, progress=False)
    assert isinstance(s.samples, dict) and len(s.samples["daf"]) == 3 * 4 * 7
    assert s.manifest["seed"] == 11 and s.manifest["samples_per_class"] == 4
    assert s.samples["daf"].min() >= 0.5 and s.samples["daf"].max() < 3.0


def test_default_config_is_the_cli_s(cli):
    assert daf.default_config() == cli("config", "default").stdout
