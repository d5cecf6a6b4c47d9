"""The native module (crates/py/src/lib.rs); use the functions of `daf` instead."""

from typing import Any, Optional

import numpy as np
import numpy.typing as npt

__version__: str

class DafError(ValueError): ...

def fit(
    values: npt.NDArray[np.float64],
    method: str,
    threshold: Optional[str],
    min_exceedances: int,
    block_size: Optional[int],
    decluster: Optional[int],
    prior: str,
    prior_scale: float,
    prior_mu: Optional[list[float]],
    prior_sigma: Optional[list[float]],
    prior_xi: Optional[list[float]],
    chains: int,
    iterations: int,
    burn_in: int,
    thin: int,
    seed: int,
    periods: list[float],
    per_period: Optional[float],
    bootstrap: int,
) -> tuple[
    str, list[str], list[npt.NDArray[np.float64]], npt.NDArray[np.int64], npt.NDArray[np.int64], list[str]
]: ...
def evt_gpd(
    threshold: float, sigma: float, xi: float, rate: float, per_period: float, periods: list[float]
) -> str: ...
def evt_gev(mu: float, sigma: float, xi: float, periods: list[float]) -> str: ...
def roughness(
    road_class: str,
    length: float,
    dx: float,
    x_start: float,
    seed: int,
    tracks: str,
    waviness: float,
    gd_n0: Optional[float],
    wheel_gauge: Optional[float],
    n_min: Optional[float],
    n_max: Optional[float],
    patch_length: Optional[float],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], float, float]: ...
def crossing(
    text: str, origin: str, base_dir: str
) -> tuple[str, list[tuple[str, npt.NDArray[np.float64]]], list[str]]: ...
def run(
    text: Optional[str],
    origin: str,
    base_dir: str,
    samples: Optional[int],
    seed: Optional[int],
    out: Optional[str],
    force: bool,
    progress: bool,
) -> tuple[dict[str, Any], str, str, str, list[str]]: ...
def default_config() -> str: ...
