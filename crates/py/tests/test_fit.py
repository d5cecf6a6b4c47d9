"""daf.fit against `daf fit`: the same numbers to the last bit."""

import csv
import threading

import numpy as np
import pytest

import daf
from conftest import col, write_column


def test_pot_equals_cli_json_and_chains(tmp_path, cli, cli_json, sample200):
    f = write_column(tmp_path / "x.csv", sample200)
    r = daf.fit(sample200, "q0.8", chains=4, iterations=20_000, seed=1)
    ref = cli_json("fit", "--input", f, "--column", "x", "--threshold", "q0.8")
    assert r.to_dict() == ref
    # The draws: every one, in chains.csv's order, bit for bit.
    out = tmp_path / "out"
    cli("fit", "--input", f, "--column", "x", "--threshold", "q0.8", "--out", out)
    rows = list(csv.DictReader(open(out / "chains.csv")))
    assert len(rows) == len(r.posterior.sigma) == 4 * 15_000
    assert np.array_equal(r.posterior.sigma, [float(x["sigma"]) for x in rows])
    assert np.array_equal(r.posterior.xi, [float(x["xi"]) for x in rows])
    assert np.array_equal(r.posterior.chain, [int(x["chain"]) for x in rows])
    assert np.array_equal(r.posterior.iteration, [int(x["iteration"]) for x in rows])
    # return_levels is return_levels.csv (empty cells are NaN).
    levels = list(csv.DictReader(open(out / "return_levels.csv")))
    for name in levels[0]:
        want = [float(x[name]) if x[name] else np.nan for x in levels]
        np.testing.assert_array_equal(col(r.return_levels, name), want, err_msg=name)


def test_attributes_are_the_json(sample200):
    r = daf.fit(sample200, iterations=6000, burn_in=2000)
    d = r.to_dict()
    assert r.mle == d["mle"] and r.upper_bound == d["upper_bound"] and r.gev == d["gev"]
    assert r.threshold == d["threshold"] and r.n_exceed == 40 == d["n_exceed"]
    assert r.diagnostics["ks"] == d["ks"] and r.diagnostics["warnings"] == d["warnings"]
    assert r.diagnostics["rhat"]["xi"] == d["posterior"]["rhat_xi"]
    assert len(col(r.diagnostics["mrl"], "threshold")) == len(d["mrl"])
    # The summary is of these draws: its mean is theirs (up to summation order).
    for p in ("sigma", "xi"):
        draws = getattr(r.posterior, p)
        assert abs(draws.mean() - d["posterior"][p]["mean"]) <= 1e-12 * abs(draws.mean())
    # to_dict is a copy: changing it changes nothing.
    d["mle"]["xi"] = 99.0
    assert r.to_dict()["mle"]["xi"] != 99.0


@pytest.mark.parametrize(
    "kw, flags",
    [
        (dict(threshold=1.1, seed=5, periods=[10, 1000]), ["--threshold", "1.1", "--seed", "5", "--periods", "10,1000"]),
        (
            dict(threshold="q0.7", prior="normal", prior_sigma=(0.05, 0.02), prior_xi=(0.0, 0.3),
                 chains=2, iterations=4000, burn_in=1000, thin=3, per_period=250.0),
            ["--threshold", "q0.7", "--prior", "normal", "--prior-sigma-mean", "0.05",
             "--prior-sigma-sd", "0.02", "--prior-xi-mean", "0.0", "--prior-xi-sd", "0.3",
             "--chains", "2", "--iterations", "4000", "--burn-in", "1000", "--thin", "3",
             "--per-period", "250"],
        ),
        (dict(threshold="q0.75", prior="flat", decluster=3, bootstrap=20, iterations=3000, burn_in=1000),
         ["--threshold", "q0.75", "--prior", "flat", "--decluster", "3", "--bootstrap", "20",
          "--iterations", "3000", "--burn-in", "1000"]),
    ],
)
def test_pot_options_equal_cli(tmp_path, cli_json, sample200, kw, flags):
    f = write_column(tmp_path / "x.csv", sample200)
    assert daf.fit(sample200, **kw).to_dict() == cli_json("fit", "--input", f, "--column", "x", *flags)


def test_auto_threshold_equals_cli(tmp_path, cli_json, sample200):
    f = write_column(tmp_path / "x.csv", sample200[:120])
    r = daf.fit(sample200[:120], "auto", iterations=3000, burn_in=1000)
    assert r.to_dict() == cli_json("fit", "--input", f, "--column", "x", "--iterations", "3000", "--burn-in", "1000")
    assert r.auto_threshold is not None


def test_block_maxima_port_pirie_equals_cli(tmp_path, cli, cli_json, portpirie):
    path, levels = portpirie
    r = daf.fit(levels, method="bm", block_size=1, seed=3)
    ref = cli_json("fit", "--input", path, "--column", "SeaLevel", "--method", "bm", "--block-size", "1", "--seed", "3")
    assert r.to_dict() == ref
    # Coles (2001) §3.4.1, Port Pirie: GEV MLE μ = 3.87, σ = 0.198, ξ = −0.050.
    assert abs(r.gev["mu"] - 3.87) < 0.005 and abs(r.gev["sigma"] - 0.198) < 0.0015
    assert abs(r.gev["xi"] + 0.050) < 0.005
    out = tmp_path / "bm"
    cli("fit", "--input", path, "--column", "SeaLevel", "--method", "bm", "--block-size", "1", "--seed", "3", "--out", out)
    rows = list(csv.DictReader(open(out / "chains.csv")))
    for p in ("mu", "sigma", "xi"):
        assert np.array_equal(getattr(r.posterior, p), [float(x[p]) for x in rows])


def test_input_kinds_give_the_same_fit(sample200):
    ref = daf.fit(sample200, iterations=3000, burn_in=1000).to_dict()
    for v in (list(sample200), tuple(sample200), sample200.astype(np.float64)[::-1][::-1].copy(),
              np.asarray(sample200, order="F")):
        assert daf.fit(v, iterations=3000, burn_in=1000).to_dict() == ref
    # Integers are numbers too.
    ints = np.arange(1, 101)
    assert daf.fit(ints, iterations=3000, burn_in=1000).to_dict() == daf.fit(
        ints.astype(float), iterations=3000, burn_in=1000).to_dict()


def test_fit_releases_the_gil(sample200):
    """While a fit runs in a thread, this thread keeps running Python."""
    ticks = 0
    t = threading.Thread(target=daf.fit, args=(sample200,), kwargs=dict(iterations=200_000))
    t.start()
    while t.is_alive():
        ticks += 1
    t.join()
    # With the GIL held the loop would be frozen for the whole fit (~1 s): a handful of ticks.
    assert ticks > 10_000
