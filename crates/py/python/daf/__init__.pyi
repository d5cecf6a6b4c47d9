"""Type stubs of the public API of `daf` (docs/python.md)."""

import os
from typing import Any, Literal, Mapping, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

Config = Union[str, os.PathLike[str], Mapping[str, Any]]
# A DataFrame when pandas is installed, else a dict of column name → array.
Table = Any

class DafError(ValueError):
    """Bad input (one line naming the argument, as the CLI's message) or a failed computation."""

class Posterior:
    summary: dict[str, Any]
    draws: dict[str, npt.NDArray[Any]]
    sigma: npt.NDArray[np.float64]
    xi: npt.NDArray[np.float64]
    mu: npt.NDArray[np.float64]
    chain: npt.NDArray[np.int64]
    iteration: npt.NDArray[np.int64]
    def __getitem__(self, key: str) -> Any: ...

class FitResult:
    method: Literal["pot", "bm"]
    posterior: Posterior
    @property
    def mle(self) -> dict[str, Any]: ...
    @property
    def return_levels(self) -> Table: ...
    @property
    def upper_bound(self) -> dict[str, Any]: ...
    @property
    def gev(self) -> dict[str, float]: ...
    @property
    def diagnostics(self) -> dict[str, Any]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_json(self) -> str: ...
    def __getattr__(self, name: str) -> Any: ...

class Study:
    samples: Table
    fits: list[dict[str, Any]]
    manifest: dict[str, Any]
    scenario: str

def fit(
    values: npt.ArrayLike,
    threshold: Union[str, float, None] = "q0.8",
    *,
    method: Literal["pot", "bm"] = "pot",
    chains: int = 4,
    iterations: int = 20_000,
    burn_in: int = 5_000,
    thin: int = 1,
    seed: int = 1,
    periods: Union[float, Sequence[float]] = (25.0, 50.0, 75.0, 100.0),
    per_period: float | None = None,
    min_exceedances: int = 20,
    block_size: int | None = None,
    decluster: int | None = None,
    prior: Literal["mle", "normal", "flat"] = "mle",
    prior_scale: float = 1.0,
    prior_mu: tuple[float, float] | None = None,
    prior_sigma: tuple[float, float] | None = None,
    prior_xi: tuple[float, float] | None = None,
    bootstrap: int = 0,
) -> FitResult: ...
@overload
def evt_params(
    kind: Literal["gpd"],
    *,
    threshold: float,
    sigma: float,
    xi: float,
    rate: float,
    per_period: float = 1.0,
    periods: Union[float, Sequence[float]] = (25.0, 50.0, 75.0, 100.0),
) -> dict[str, Any]: ...
@overload
def evt_params(
    kind: Literal["gev"],
    *,
    mu: float,
    sigma: float,
    xi: float,
    periods: Union[float, Sequence[float]] = (25.0, 50.0, 75.0, 100.0),
) -> dict[str, Any]: ...
def roughness(
    road_class: str,
    length: float,
    *,
    dx: float = 0.05,
    x_start: float = 0.0,
    seed: int = 1,
    tracks: Literal["identical", "independent", "coherent"] = "coherent",
    waviness: float = 2.0,
    gd_n0: float | None = None,
    wheel_gauge: float | None = None,
    n_min: float | None = None,
    n_max: float | None = None,
    patch_length: float | None = None,
) -> dict[str, npt.NDArray[np.float64]]: ...
@overload
def crossing(config: Config, *, summary: Literal[False] = False) -> Table: ...
@overload
def crossing(config: Config, *, summary: Literal[True]) -> tuple[Table, dict[str, Any]]: ...
def run(
    config: Config | None = None,
    samples: int | None = None,
    seed: int | None = None,
    out: Union[str, os.PathLike[str], None] = None,
    progress: bool = True,
    *,
    force: bool = False,
) -> Study: ...
def default_config() -> str: ...
