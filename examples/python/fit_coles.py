"""Worked example of the `daf` Python package on two data sets shipped in the repository, the
classic ones of Coles (2001), *An Introduction to Statistical Modeling of Extreme Values*:

1. Port Pirie, South Australia: 65 annual maximum sea levels (m), 1923–1987 (Coles §3.4.1).
   Block maxima are already given, so a GEV fit with one value per block (`method="bm"`,
   `block_size=1`); periods are years.
2. South-west England: 17 531 daily rainfall totals (mm), 1914–1962 (Coles §4.4.1). Peaks over
   the threshold u = 30 mm with a GPD; 365 observations per year, so periods are years.

Each fit prints its MLE beside Coles' published one, the return levels with their 95 % posterior
credible intervals, and the MCMC diagnostics; with matplotlib installed it also draws a return
level plot and a QQ plot of each into `coles_fits.png`.

Run from the repository root, after `pip install ./crates/py`:

    python examples/python/fit_coles.py
"""

from pathlib import Path

import numpy as np

import daf

DATA = Path(__file__).resolve().parents[2] / "crates" / "evt" / "tests" / "data"
# Return periods (years) of the curves, and those printed.
PERIODS = [1.2, 1.5, 2, 3, 5, 7, 10, 15, 25, 35, 50, 75, 100, 150, 200, 300, 500]
SHOWN = {2, 10, 50, 100, 500}


def show(title, fit, published):
    print(f"\n== {title}")
    print(fit)
    for name, value in published.items():
        print(f"  {name:6} ours {fit.mle[name]: .4f} (se {fit.mle['se_' + name]:.4f})   Coles {value}")
    rl = fit.return_levels
    print("  T (years)   MLE       posterior mean   95 % credible")
    for t, m, pm, lo, hi in zip(rl["period"], rl["mle"], rl["post_mean"], rl["post_q025"], rl["post_q975"]):
        if t in SHOWN:
            print(f"  {t:8.0f}   {m:8.3f}   {pm:8.3f}        [{lo:.3f}, {hi:.3f}]")
    d = fit.diagnostics
    print("  R-hat", {k: round(v, 4) for k, v in d["rhat"].items()},
          " ESS", {k: round(v) for k, v in d["ess_bulk"].items()})
    print(f"  KS D = {d['ks']['statistic']:.4f}, AD A² = {d['ad']['statistic']:.4f}")
    for w in d["warnings"]:
        print("  warning:", w)


def main():

    sea = np.loadtxt(DATA / "portpirie.csv", delimiter=",", skiprows=1, usecols=1)
    pirie = daf.fit(sea, method="bm", block_size=1, periods=PERIODS, seed=1)
    # Coles (2001) §3.4.1: μ = 3.87 (0.028), σ = 0.198 (0.020), ξ = −0.050 (0.098).
    show("Port Pirie annual maxima, GEV", pirie, {"mu": "3.87 (0.028)", "sigma": "0.198 (0.020)", "xi": "-0.050 (0.098)"})

    rain = np.loadtxt(DATA / "rain.csv", skiprows=1)
    storms = daf.fit(rain, 30.0, per_period=365.0, periods=PERIODS, seed=1)
    # Coles (2001) §4.4.1: σ = 7.44 (0.958), ξ = 0.184 (0.101) above u = 30 mm.
    show("Daily rainfall above 30 mm, GPD", storms, {"sigma": "7.44 (0.958)", "xi": "0.184 (0.101)"})

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("\n(matplotlib is not installed: no figure)")
        return
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    cases = [
        (pirie, sea, 1.0, "m", "Port Pirie sea level", "annual maximum"),
        (storms, rain, 365.0, "mm", "daily rainfall", "excess over u = 30"),
    ]
    for row, (fit, data, per_year, unit, label, qq_what) in enumerate(cases):
        rl = fit.return_levels
        ax = axes[row][0]
        # The data at their empirical return periods, (N + 1)/(rank · observations per year).
        top = np.sort(data)[::-1][: fit.n_exceed if fit.method == "pot" else len(data)]
        ax.plot((len(data) + 1) / (np.arange(1, len(top) + 1) * per_year), top, "k.", ms=4, label="data")
        ax.fill_between(rl["period"], rl["post_q025"], rl["post_q975"], alpha=0.3, label="95 % credible")
        ax.plot(rl["period"], rl["post_mean"], label="posterior mean")
        ax.plot(rl["period"], rl["mle"], "--", label="MLE")
        ax.set_xscale("log")
        ax.set_xlabel("return period (years)")
        ax.set_ylabel(f"return level ({unit})")
        ax.set_title(label)
        ax.legend()
        qq = fit.diagnostics["qq"]
        ax = axes[row][1]
        ax.plot(qq["model"], qq["empirical"], "o", ms=3)
        lo, hi = min(qq["model"]), max(qq["model"])
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        ax.set_xlabel(f"model quantile, {qq_what} ({unit})")
        ax.set_ylabel(f"empirical quantile, {qq_what} ({unit})")
        ax.set_title(f"QQ plot, {label}")
    fig.tight_layout()
    out = Path("coles_fits.png")
    fig.savefig(out, dpi=120)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
