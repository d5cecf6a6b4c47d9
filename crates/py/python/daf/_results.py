"""Result objects: a fit, its posterior, a study; and tables as DataFrames when pandas is
installed."""

from __future__ import annotations

import json

# None until the first table: pandas is imported then, if at all (not by `import daf`).
_HAS_PANDAS = None


def table(columns: dict):
    """A DataFrame of ``columns`` when pandas is importable, else the dict of arrays itself."""
    global _HAS_PANDAS
    if _HAS_PANDAS is None:
        try:
            import pandas  # noqa: F401

            _HAS_PANDAS = True
        except ImportError:
            _HAS_PANDAS = False
    if _HAS_PANDAS:
        import pandas as pd

        return pd.DataFrame(columns)
    return columns


def _columns(rows: list, spec: list) -> dict:
    """Float columns ``name → array`` of ``rows`` (dicts), each column read by a function."""
    import numpy as np

    out = {}
    for name, get in spec:
        out[name] = np.array([_num(get(r)) for r in rows], dtype=float)
    return out


def _num(v):
    return float("nan") if v is None else v


class Posterior:
    """The MCMC posterior: ``draws`` (parameter → array of every kept draw, chains one after
    the other; ``chain`` and ``iteration`` say where each came from, as ``chains.csv``) and
    ``summary`` (means, sds, quantiles, R-hat, ESS, MCSE, acceptance: the JSON's
    ``posterior``). ``posterior.sigma`` is ``posterior.draws["sigma"]``."""

    def __init__(self, summary: dict, draws: dict, chain, iteration):
        self.summary = summary
        self.draws = dict(draws)
        self.draws["chain"] = chain
        self.draws["iteration"] = iteration

    def __getattr__(self, name):
        draws = self.__dict__.get("draws", {})
        if name in draws:
            return draws[name]
        raise AttributeError(name)

    def __getitem__(self, key):
        return self.summary[key]

    def __repr__(self) -> str:
        n = len(self.draws["chain"])
        names = ", ".join(k for k in self.draws if k not in ("chain", "iteration"))
        return f"<daf.Posterior: {n} draws of {names}>"


class FitResult:
    """A fit of :func:`daf.fit`.

    - ``mle``: the maximum-likelihood estimates, standard errors, covariance and intervals.
    - ``posterior``: a :class:`Posterior` (draws as numpy arrays and their summary).
    - ``return_levels``: one row per return period, the columns of ``return_levels.csv``
      (a DataFrame with pandas, else a dict of arrays; ``NaN`` where the JSON has ``null``).
    - ``upper_bound``: the upper end point (MLE, posterior, ``P(ξ < 0)``).
    - ``gev``: the GEV of the per-period maximum (pot: the Poisson–GPD map at the MLE; bm: the
      MLE itself).
    - ``diagnostics``: goodness of fit (``ks``, ``ad``), the chains' R-hat, ESS, MCSE and
      acceptance, ``warnings``, and the ``qq`` (and for pot ``mrl``, ``stability``) tables.

    Every other key of the JSON is an attribute too (``threshold``, ``n_exceed``, ``rate``…).
    ``to_dict()`` is the JSON of ``daf fit --json`` for the same data and options.
    """

    def __init__(self, text: str, draws: dict, chain, iteration):
        self._json = text
        self._doc = json.loads(text)
        self.method = "bm" if self._doc.get("method") == "bm" else "pot"
        self.posterior = Posterior(self._doc["posterior"], draws, chain, iteration)

    def to_dict(self) -> dict:
        """The document ``daf fit --json`` prints (a fresh copy)."""
        return json.loads(self._json)

    def to_json(self) -> str:
        """The text ``daf fit --json`` prints, without its final newline."""
        return self._json

    @property
    def mle(self) -> dict:
        return self._doc["mle"]

    @property
    def upper_bound(self) -> dict:
        return self._doc["upper_bound"]

    @property
    def gev(self) -> dict:
        if self.method == "pot":
            return self._doc["gev"]
        m = self._doc["mle"]
        return {"mu": m["mu"], "sigma": m["sigma"], "xi": m["xi"]}

    @property
    def return_levels(self):
        rows = self._doc["return_levels"]
        if self.method == "pot":
            spec = [
                ("period", lambda r: r["period"]),
                ("m", lambda r: r["m"]),
                ("expected_exceedances", lambda r: r["expected_exceedances"]),
            ]
        else:
            spec = [("period", lambda r: r["period"]), ("blocks", lambda r: r["blocks"])]
        spec += [
            ("mle", lambda r: r["mle"]),
            ("mle_lo", lambda r: r["mle_ci"][0]),
            ("mle_hi", lambda r: r["mle_ci"][1]),
            ("profile_lo", lambda r: r["mle_ci_profile"][0]),
            ("profile_hi", lambda r: r["mle_ci_profile"][1]),
            ("post_mean", lambda r: r["posterior"]["mean"]),
            ("post_q025", lambda r: r["posterior"]["q025"]),
            ("post_q50", lambda r: r["posterior"]["q50"]),
            ("post_q975", lambda r: r["posterior"]["q975"]),
        ]
        if self.method == "pot":
            spec += [
                ("gev_mle", lambda r: r["gev"]["mle"]),
                ("gev_post_mean", lambda r: r["gev"]["posterior"]["mean"]),
                ("gev_post_q025", lambda r: r["gev"]["posterior"]["q025"]),
                ("gev_post_q50", lambda r: r["gev"]["posterior"]["q50"]),
                ("gev_post_q975", lambda r: r["gev"]["posterior"]["q975"]),
            ]
        return table(_columns(rows, spec))

    @property
    def diagnostics(self) -> dict:
        d = self._doc
        post = d["posterior"]
        names = ("mu", "sigma", "xi") if self.method == "bm" else ("sigma", "xi")
        out = {
            "ks": d["ks"],
            "ad": d["ad"],
            "rhat": {p: post.get(f"rhat_{p}") for p in names},
            "ess_bulk": {p: post.get(f"ess_{p}") for p in names},
            "ess_tail": {p: post.get(f"ess_tail_{p}") for p in names},
            "mcse": {p: post.get(f"mcse_{p}") for p in names if f"mcse_{p}" in post},
            "acceptance": {p: post[f"acceptance_{p}"] for p in names if f"acceptance_{p}" in post},
            "warnings": d["warnings"],
            "qq": table(
                _columns(
                    d["qq"],
                    [(k, (lambda k: lambda r: r[k])(k)) for k in ("p", "empirical", "model", "model_cdf")],
                )
            ),
        }
        if self.method == "pot":
            mrl = ("threshold", "n_exceed", "mean_excess", "lo", "hi")
            stab = ("threshold", "n_exceed", "sigma_star", "sigma_star_lo", "sigma_star_hi",
                    "xi", "xi_lo", "xi_hi")
            out["mrl"] = table(_columns(d["mrl"], [(k, (lambda k: lambda r: r[k])(k)) for k in mrl]))
            out["stability"] = table(
                _columns(d["stability"], [(k, (lambda k: lambda r: r[k])(k)) for k in stab])
            )
        return out

    def __getattr__(self, name):
        doc = self.__dict__.get("_doc", {})
        if name in doc:
            return doc[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        d = self._doc
        m = d["mle"]
        if self.method == "pot":
            return (
                f"<daf.FitResult pot: u = {d['threshold']:.6g}, n_u = {d['n_exceed']}, "
                f"MLE σ = {m['sigma']:.5g}, ξ = {m['xi']:.5g}>"
            )
        return (
            f"<daf.FitResult bm: {d['n_blocks']} blocks, MLE μ = {m['mu']:.5g}, "
            f"σ = {m['sigma']:.5g}, ξ = {m['xi']:.5g}>"
        )


class Study:
    """A study of :func:`daf.run`: ``samples`` (the columns of ``samples.csv``; a DataFrame
    with pandas, else a dict of arrays), ``fits`` (the records of ``fits.json``), ``manifest``
    (``manifest.json`` as a dict) and ``scenario`` (the resolved scenario's TOML)."""

    def __init__(self, columns: dict, fits_json: str, manifest_json: str, scenario: str):
        import numpy as np

        for k in ("class", "girder"):
            columns[k] = np.array(columns[k], dtype=object)
        self.samples = table(columns)
        self.fits = json.loads(fits_json)["fits"]
        self.manifest = json.loads(manifest_json)
        self.scenario = scenario

    def __repr__(self) -> str:
        n = len(self.fits)
        rows = len(self.samples["daf"])
        return f"<daf.Study: {rows} sample rows, {n} fits>"
