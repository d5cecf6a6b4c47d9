"""The public functions: argument checks (each error a one-line DafError naming the argument),
the call into the native module, and the shaping of results."""

from __future__ import annotations

import functools
import json
import numbers
import os
import warnings

from . import _daf
from ._daf import DafError
from ._results import FitResult, Study, table

_PERIODS = (25.0, 50.0, 75.0, 100.0)


def _checked(func):
    """Report an unknown or missing keyword as a DafError naming it (not a TypeError).

    Reads the parameters from the code object: `inspect` would double the import time."""
    code = func.__code__
    names = code.co_varnames[: code.co_argcount + code.co_kwonlyargcount]
    positional = code.co_varnames[: code.co_argcount]
    required = positional[: code.co_argcount - len(func.__defaults__ or ())]
    known = ", ".join(names)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        for k in kwargs:
            if k not in names:
                raise DafError(f"{k}: unknown keyword of daf.{func.__name__} (known: {known})")
        if len(args) > len(positional):
            raise DafError(
                f"daf.{func.__name__}: {len(args)} positional arguments given, at most "
                f"{len(positional)} ({', '.join(positional)}); give the others by keyword"
            )
        for i, k in enumerate(positional[: len(args)]):
            if k in kwargs:
                raise DafError(f"{k}: given twice, by position and by keyword")
        missing = [k for k in required[len(args) :] if k not in kwargs]
        if missing:
            raise DafError(f"daf.{func.__name__}: missing argument {missing[0]}")
        return func(*args, **kwargs)

    return wrapper


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _float(name: str, v) -> float:
    if not _is_number(v):
        raise DafError(f"{name}: {v!r} is not a number")
    return float(v)


def _opt_float(name: str, v):
    return None if v is None else _float(name, v)


def _int(name: str, v, minimum: int = 0, maximum: int = 2**64 - 1) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        if _is_number(v) and float(v).is_integer():
            v = int(v)
        else:
            raise DafError(f"{name}: {v!r} is not a whole number")
    v = int(v)
    if v < minimum:
        raise DafError(f"{name}: {v} must be at least {minimum}")
    if v > maximum:
        raise DafError(f"{name}: {v} is more than {maximum}")
    return v


def _opt_int(name: str, v, **limits):
    return None if v is None else _int(name, v, **limits)


def _str(name: str, v, choices) -> str:
    if not isinstance(v, str) or v.strip().lower() not in choices:
        raise DafError(f"{name}: {v!r} is not one of {', '.join(choices)}")
    return v.strip().lower()


def _floats(name: str, v) -> list:
    if _is_number(v):
        return [float(v)]
    if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
        raise DafError(f"{name}: {v!r} is not a number or a sequence of numbers")
    out = []
    for i, x in enumerate(v):
        if not _is_number(x):
            raise DafError(f"{name}: element {i} ({x!r}) is not a number")
        out.append(float(x))
    return out


def _pair(name: str, v):
    if v is None:
        return None
    p = _floats(name, v)
    if len(p) != 2:
        raise DafError(f"{name}: give (mean, sd), two numbers, not {len(p)}")
    return p


def _values(values):
    """A 1-D float64 array of the data; non-numeric, 2-D and empty input refused here, NaN and
    infinities by the engine (which names the element)."""
    import numpy as np

    try:
        a = np.asarray(values)
    except Exception as e:  # a ragged list, an object numpy cannot hold
        raise DafError(f"values: not an array of numbers ({e})") from None
    if a.dtype.kind not in "iuf":
        raise DafError(
            f"values: an array of {a.dtype} is not numeric (give numbers, e.g. a float array)"
        )
    if a.ndim != 1:
        raise DafError(f"values: a {a.ndim}-D array of shape {a.shape}; give one column (1-D)")
    return np.ascontiguousarray(a, dtype=np.float64)


def _threshold(v):
    if v is None:
        return None
    if isinstance(v, str):
        return v
    if _is_number(v):
        return repr(float(v))
    raise DafError(f"threshold: {v!r} is not a number, a quantile like 'q0.85', or 'auto'")


def _warn(messages) -> None:
    for w in messages:
        warnings.warn(f"daf: {w}", stacklevel=4)


@_checked
def fit(
    values,
    threshold="q0.8",
    *,
    method="pot",
    chains=4,
    iterations=20_000,
    burn_in=5_000,
    thin=1,
    seed=1,
    periods=_PERIODS,
    per_period=None,
    min_exceedances=20,
    block_size=None,
    decluster=None,
    prior="mle",
    prior_scale=1.0,
    prior_mu=None,
    prior_sigma=None,
    prior_xi=None,
    bootstrap=0,
) -> FitResult:
    """Fit the extremes of ``values`` (``daf fit``); see docs/python.md and docs/evt.md.

    ``method="pot"`` (default): peaks over ``threshold`` — a value (``1.25``), an empirical
    quantile (``"q0.8"``, the default here) or ``"auto"`` (ForwardStop, ~4000 refits: seconds,
    the CLI's default) — with a generalized Pareto (GPD) tail. ``method="bm"``: a GEV fit of the
    maxima of blocks of ``block_size`` consecutive values (give ``threshold=None``).

    Both give the MLE with standard errors and profile intervals, KS and Anderson–Darling
    goodness of fit (``bootstrap`` replicates for their p-values), ``chains`` MCMC chains of
    ``iterations`` (``burn_in`` of them discarded, every ``thin``-th kept) under the ``prior``
    (``"mle"``: Normal priors centred on the MLE with sds ``prior_scale`` × its standard errors;
    ``"normal"``: give ``prior_sigma=(mean, sd)``, ``prior_xi=(mean, sd)`` and, for bm,
    ``prior_mu``; ``"flat"``), and return levels for the return ``periods`` T, a period holding
    ``per_period`` observations (pot) or blocks (bm), default 1. ``decluster=R`` keeps the
    maxima of clusters of exceedances separated by fewer than R values (pot).

    Same data and options as ``daf fit --json`` give the same numbers: ``result.to_dict()``
    equals the JSON the CLI prints. Raises :class:`DafError` on bad input.
    """
    data = _values(values)
    method = _str("method", method, ("pot", "bm"))
    if method == "bm" and isinstance(threshold, str) and threshold == "q0.8":
        threshold = None  # the POT default does not apply to block maxima
    args = (
        data,
        method,
        _threshold(threshold),
        _int("min_exceedances", min_exceedances),
        _opt_int("block_size", block_size, minimum=-(2**62), maximum=2**62),
        _opt_int("decluster", decluster, minimum=-(2**62), maximum=2**62),
        _str("prior", prior, ("mle", "normal", "flat")),
        _float("prior_scale", prior_scale),
        _pair("prior_mu", prior_mu),
        _pair("prior_sigma", prior_sigma),
        _pair("prior_xi", prior_xi),
        _int("chains", chains),
        _int("iterations", iterations),
        _int("burn_in", burn_in),
        _int("thin", thin),
        _int("seed", seed),
        _floats("periods", periods),
        _opt_float("per_period", per_period),
        _int("bootstrap", bootstrap),
    )
    text, names, draws, chain, iteration, warns = _daf.fit(*args)
    _warn(warns)
    return FitResult(text, dict(zip(names, draws)), chain, iteration)


@_checked
def evt_params(
    kind,
    *,
    threshold=None,
    sigma=None,
    xi=None,
    rate=None,
    mu=None,
    per_period=1.0,
    periods=_PERIODS,
) -> dict:
    """Return levels, the GEV map and the upper end point from given parameters
    (``daf evt params gpd|gev --json``; equal to its JSON).

    ``evt_params("gpd", threshold=u, sigma=σ, xi=ξ, rate=λ_u, per_period=M, periods=T)``: the
    POT level ``u + σ/ξ((T·M·λ_u)^ξ − 1)``, the GEV of the per-period maximum and its level.
    ``evt_params("gev", mu=μ, sigma=σ, xi=ξ, periods=T)``: the GEV level
    ``μ + σ/ξ((−ln(1 − 1/T))^(−ξ) − 1)``.
    """
    kind = _str("kind", kind, ("gpd", "gev"))

    def need(name, v):
        if v is None:
            raise DafError(f"{name}: needed by evt_params({kind!r})")
        return _float(name, v)

    def unused(name, v):
        if v is not None:
            raise DafError(f"{name}: not a parameter of evt_params({kind!r})")

    ps = _floats("periods", periods)
    if kind == "gpd":
        unused("mu", mu)
        text = _daf.evt_gpd(
            need("threshold", threshold),
            need("sigma", sigma),
            need("xi", xi),
            need("rate", rate),
            _float("per_period", per_period),
            ps,
        )
    else:
        unused("threshold", threshold)
        unused("rate", rate)
        if per_period != 1.0:
            raise DafError("per_period: not a parameter of evt_params('gev')")
        text = _daf.evt_gev(need("mu", mu), need("sigma", sigma), need("xi", xi), ps)
    return json.loads(text)


@_checked
def roughness(
    road_class,
    length,
    *,
    dx=0.05,
    x_start=0.0,
    seed=1,
    tracks="coherent",
    waviness=2.0,
    gd_n0=None,
    wheel_gauge=None,
    n_min=None,
    n_max=None,
    patch_length=None,
) -> dict:
    """An ISO 8608 road profile, one lane's two wheel paths (``daf roughness``; the same
    numbers as its CSV).

    ``road_class`` ``"A"`` … ``"H"``, or ``"custom"`` with ``gd_n0`` (m³) and ``waviness``;
    ``length``, ``dx``, ``x_start``, ``wheel_gauge`` and ``patch_length`` in m; the band
    ``n_min`` … ``n_max`` in cycle/m; ``tracks`` ``"identical"``, ``"independent"`` or
    ``"coherent"``. Returns ``{"x_m", "left_m", "right_m"}`` as float arrays (m, elevation up).
    """
    if not isinstance(road_class, str):
        raise DafError(f"road_class: {road_class!r} is not a class name such as 'B'")
    if not isinstance(tracks, str):
        raise DafError(f"tracks: {tracks!r}: expected identical, independent or coherent")
    x, left, right, _gd, _sigma = _daf.roughness(
        road_class,
        _float("length", length),
        _float("dx", dx),
        _float("x_start", x_start),
        _int("seed", seed),
        tracks,
        _float("waviness", waviness),
        _opt_float("gd_n0", gd_n0),
        _opt_float("wheel_gauge", wheel_gauge),
        _opt_float("n_min", n_min),
        _opt_float("n_max", n_max),
        _opt_float("patch_length", patch_length),
    )
    return {"x_m": x, "left_m": left, "right_m": right}


def _config(config):
    """(TOML text, origin for messages, base directory) of a path, a TOML string or a dict."""
    if config is None:
        return None, "config", os.getcwd()
    if isinstance(config, dict):
        try:
            text = _daf_toml(config)
        except (TypeError, ValueError) as e:
            raise DafError(f"config: the dict is not a TOML document: {e}") from None
        return text, "config", os.getcwd()
    if isinstance(config, str) and ("\n" in config or "=" in config or "[" in config):
        return config, "config", os.getcwd()
    if isinstance(config, (str, os.PathLike)):
        p = os.fspath(config)
        try:
            with open(p, encoding="utf-8") as f:
                text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise DafError(f"config {p}: cannot read: {e}") from None
        return text, p, os.path.dirname(p) or "."
    raise DafError(f"config: {type(config).__name__} is not a path, a TOML string or a dict")


def _daf_toml(d: dict, prefix: str = "") -> str:
    """TOML text of a dict of tables, arrays of tables and scalars."""
    scalars, tables, arrays = [], [], []
    for k, v in d.items():
        if not isinstance(k, str):
            raise TypeError(f"key {k!r} is not a string")
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            scalars.append(f"{_toml_key(k)} = {_toml_value(v, prefix + k)}")
    out = "\n".join(scalars) + ("\n" if scalars else "")
    for k, v in tables:
        name = prefix + _toml_key(k)
        out += f"\n[{name}]\n" + _daf_toml(v, name + ".")
    for k, v in arrays:
        name = prefix + _toml_key(k)
        for item in v:
            out += f"\n[[{name}]]\n" + _daf_toml(item, name + ".")
    return out


def _toml_key(k: str) -> str:
    bare = k and all(c.isalnum() or c in "_-" for c in k) and k.isascii()
    return k if bare else json.dumps(k)


def _toml_value(v, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        f = float(v)
        if f != f or f in (float("inf"), float("-inf")):
            return "nan" if f != f else ("inf" if f > 0 else "-inf")
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x, key) for x in v) + "]"
    if v is None:
        raise ValueError(f"{key}: None has no TOML form (leave the key out)")
    raise TypeError(f"{key}: {type(v).__name__} has no TOML form")


@_checked
def crossing(config, *, summary=False):
    """One deterministic crossing (``daf pass``).

    ``config``: a scenario file's path, its TOML text, or the same as a dict
    (``{"bridge": {...}, "vehicle": [{...}], "simulation": {...}, ...}``; every key in
    docs/bridge.md). Returns the history of ``history.csv`` — ``t_s`` and, per output location,
    ``dyn_m_<fraction>`` and ``sta_m_<fraction>`` (m) — as a DataFrame when pandas is installed,
    else a dict of float arrays. With ``summary=True``, returns ``(history, summary)``, the
    second the dict of ``summary.json``.
    """
    text, origin, base = _config(config)
    if not isinstance(summary, bool):
        raise DafError(f"summary: {summary!r} is not True or False")
    summary_json, columns, warns = _daf.crossing(text, origin, base)
    _warn(warns)
    history = table(dict(columns))
    if summary:
        return history, json.loads(summary_json)
    return history


@_checked
def run(config=None, samples=None, seed=None, out=None, progress=True, *, force=False) -> Study:
    """A whole study (``daf run``): every sample, then the fits.

    ``config``: a scenario (path, TOML text or dict) or None for the built-in default (the
    paper's case, :func:`default_config`); ``samples`` and ``seed`` override ``study.samples``
    and ``study.seed``. With ``out``, the CLI's result files are written there too
    (``samples.csv``, ``fits.json``, the report, ``scenario.toml``, ``manifest.json`` last); a
    non-empty folder is refused unless ``force=True``. ``progress`` reports on stderr.

    Returns a :class:`Study`: ``.samples`` (a DataFrame with pandas, else a dict of arrays; the
    columns of ``samples.csv``), ``.fits`` (``fits.json``'s records) and ``.manifest``.
    """
    text, origin, base = _config(config)
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise DafError(f"out: {out!r} is not a folder path")
    if not isinstance(progress, bool):
        raise DafError(f"progress: {progress!r} is not True or False")
    if not isinstance(force, bool):
        raise DafError(f"force: {force!r} is not True or False")
    cols, fits, manifest, scenario, warns = _daf.run(
        text,
        origin,
        base,
        _opt_int("samples", samples),
        _opt_int("seed", seed),
        None if out is None else os.fspath(out),
        force,
        progress,
    )
    _warn(warns)
    return Study(cols, fits, manifest, scenario)


def default_config() -> str:
    """The default scenario (the paper's case) as TOML, every key commented
    (``daf config default``)."""
    return _daf.default_config()
