"""Bad input: a DafError (a ValueError) with one line naming the argument; never a crash."""

import numpy as np
import pytest

import daf

GOOD = 1.0 + np.random.default_rng(1).gamma(2.0, 0.05, size=100)


def fails(fn, *args, names, **kw):
    with pytest.raises(daf.DafError) as e:
        fn(*args, **kw)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(names), msg
    return msg


def test_daf_error_is_a_value_error():
    assert issubclass(daf.DafError, ValueError)


@pytest.mark.parametrize(
    "values, what",
    [
        (["a", "b", "c"], "not numeric"),
        (np.array(["1.0", "2.0"]), "not numeric"),
        ([1.0, None, 2.0], "not numeric"),
        ([[1.0, 2.0], [3.0, 4.0]], "2-D"),
        (np.ones((10, 2)), "2-D"),
        (3.0, "0-D"),
        ([[1.0], [2.0, 3.0]], "not"),
        ([True, False, True], "not numeric"),
        ([1 + 2j, 3j], "not numeric"),
    ],
)
def test_values_not_a_numeric_column(values, what):
    assert what in fails(daf.fit, values, names="values:")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_values_nan_inf(bad):
    v = GOOD.copy()
    v[17] = bad
    assert "element 17" in fails(daf.fit, v, names="values:")


def test_too_few_values_and_exceedances():
    fails(daf.fit, [1.0, 2.0], names="data:")
    assert "exceedances" in fails(daf.fit, GOOD[:30], names="only")


@pytest.mark.parametrize("threshold", ["q1.5", "q0", "abc", "q", "", "nan", [0.5], "1e400"])
def test_bad_threshold(threshold):
    fails(daf.fit, GOOD, threshold, names="threshold:")


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(chains=0), "chains:"),
        (dict(chains="4"), "chains:"),
        (dict(chains=2.5), "chains:"),
        (dict(iterations=100, burn_in=200), "burn_in:"),
        (dict(thin=0), "thin:"),
        (dict(seed=-1), "seed:"),
        (dict(seed=2**64), "seed:"),
        (dict(periods=[0.5]), "periods:"),
        (dict(periods=[]), "periods:"),
        (dict(periods=["x"]), "periods:"),
        (dict(periods=[np.nan]), "periods:"),
        (dict(per_period=-1.0), "per_period:"),
        (dict(prior="jeffreys"), "prior:"),
        (dict(prior="normal"), "prior=\"normal\" needs prior_sigma"),
        (dict(prior="normal", prior_sigma=(0.1, -1), prior_xi=(0, 1)), "prior_sigma[1]"),
        (dict(prior="normal", prior_sigma=(0.1,), prior_xi=(0, 1)), "prior_sigma:"),
        (dict(prior_scale=0.0), "prior_scale:"),
        (dict(method="gev"), "method:"),
        (dict(block_size=10), "block_size:"),
        (dict(decluster=0), "decluster:"),
        (dict(min_exceedances=2), "min_exceedances:"),
        (dict(bootstrap=10**6), "bootstrap:"),
        (dict(colour="red"), "colour: unknown keyword"),
        (dict(threshhold="q0.8"), "threshhold: unknown keyword"),
    ],
)
def test_bad_fit_options(kw, name):
    fails(daf.fit, GOOD, names=name, **kw)


def test_bad_block_maxima_options():
    fails(daf.fit, GOOD, method="bm", names="method=\"bm\": give block_size")
    fails(daf.fit, GOOD, method="bm", block_size=0, names="block_size:")
    fails(daf.fit, GOOD, method="bm", block_size=50, names="block_size:")
    fails(daf.fit, GOOD, method="bm", block_size=5, threshold="q0.9", names="threshold:")


def test_missing_argument():
    fails(daf.fit, names="daf.fit: missing")


@pytest.mark.parametrize(
    "args, kw, name",
    [
        (("gumbel",), {}, "kind:"),
        (("gpd",), dict(sigma=1.0, xi=0.1, rate=0.1), "threshold: needed"),
        (("gpd",), dict(threshold=1.0, sigma=-1.0, xi=0.1, rate=0.1), "sigma:"),
        (("gpd",), dict(threshold=1.0, sigma=1.0, xi=0.1, rate=1.5), "rate:"),
        (("gpd",), dict(threshold=1.0, sigma=1.0, xi=np.nan, rate=0.1), "xi:"),
        (("gpd",), dict(threshold=1.0, sigma=1.0, xi=0.1, rate=0.1, mu=2.0), "mu: not a parameter"),
        (("gev",), dict(mu=1.0, sigma=1.0, xi=0.1, periods=[1.0]), "periods:"),
        (("gev",), dict(mu="a", sigma=1.0, xi=0.1), "mu:"),
        (("gev",), dict(mu=1.0, sigma=1.0, xi=0.1, shape=2), "shape: unknown keyword"),
    ],
)
def test_bad_evt_params(args, kw, name):
    fails(daf.evt_params, *args, names=name, **kw)


@pytest.mark.parametrize(
    "args, kw, name",
    [
        (("Z", 10.0), {}, "road_class:"),
        (("none", 10.0), {}, "road_class:"),
        (("B", -10.0), {}, "length"),
        (("B", 10.0), dict(dx=0.0), "dx:"),
        (("B", 10.0), dict(tracks="paired"), "tracks:"),
        (("custom", 10.0), {}, "gd_n0:"),
        ((3, 10.0), {}, "road_class:"),
        (("B", 10.0), dict(spacing=1.0), "spacing: unknown keyword"),
    ],
)
def test_bad_roughness(args, kw, name):
    fails(daf.roughness, *args, names=name, **kw)


def test_bad_crossing_configs(tmp_path):
    fails(daf.crossing, tmp_path / "missing.toml", names=f"config {tmp_path / 'missing.toml'}: cannot read")
    msg = fails(daf.crossing, "[bridge]\nspan = -3\n", names="config:")
    assert "span" in msg
    fails(daf.crossing, {"bridge": {"span": 25.0, "colour": "red"}}, names="config:")
    fails(daf.crossing, {"bridge": {"span": None}}, names="config:")
    fails(daf.crossing, "[bridge\n", names="config:")
    fails(daf.crossing, 42, names="config:")


def test_bad_run_arguments(tmp_path):
    fails(daf.run, samples=0, progress=False, names="samples=0:")
    fails(daf.run, {"study": {"classes": ["Q"]}}, progress=False, names="config:")
    fails(daf.run, seed=-1, names="seed:")
    fails(daf.run, progress="yes", names="progress:")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    fails(daf.run, {"study": {"samples": 1}}, out=tmp_path / "busy", progress=False, names="out ")
    fails(daf.run, jobs=2, names="jobs: unknown keyword")
