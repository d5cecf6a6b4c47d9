"""daf: extreme dynamic amplification factors of highway bridges, from Python.

The same engine as the ``daf`` command line, called in-process: for the same data and options
every function returns the numbers the CLI prints, to the last bit.

- :func:`fit` — peaks-over-threshold (GPD) or block-maxima (GEV) fit with MLE, goodness of fit,
  MCMC posterior, return levels and upper bound (``daf fit``).
- :func:`evt_params` — return levels and bounds from given parameters (``daf evt params``).
- :func:`roughness` — an ISO 8608 road profile (``daf roughness``).
- :func:`crossing` — one deterministic vehicle crossing (``daf pass``).
- :func:`run` — a whole study (``daf run``).

Every error is a :class:`DafError` (a ``ValueError``) with one line naming the argument.
pandas is optional: where it is installed, tables come as DataFrames.
"""

from ._daf import DafError, __version__
from ._api import crossing, default_config, evt_params, fit, roughness, run
from ._results import FitResult, Posterior, Study

__all__ = [
    "DafError",
    "FitResult",
    "Posterior",
    "Study",
    "__version__",
    "crossing",
    "default_config",
    "evt_params",
    "fit",
    "roughness",
    "run",
]
