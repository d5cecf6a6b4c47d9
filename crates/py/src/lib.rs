//! `daf._daf`: the native half of the Python package `daf` (crates/py/python/daf holds the
//! other half, which checks arguments and shapes results).
//!
//! Each function here converts Python values to Rust, runs the matching [`adapter`] function with
//! the GIL released, and converts back. Errors become `daf.DafError` (a `ValueError`) carrying
//! the one-line message; a panic inside the computation becomes a `DafError` too, never a crash.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

mod adapter;

create_exception!(
    daf,
    DafError,
    PyValueError,
    "An error of daf: bad input (a one-line message naming the argument, as the CLI's) or a \
     computation that failed."
);

/// Run `f` without the GIL; an adapter error or a panic becomes a `DafError`.
fn compute<T: Send>(py: Python<'_>, f: impl FnOnce() -> adapter::Result<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(DafError::new_err(e.message)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_string());
            Err(DafError::new_err(format!("internal error (please report): {what}")))
        }
    }
}

fn array<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

fn config(text: Option<String>, origin: String, base_dir: String) -> Option<adapter::Config> {
    text.map(|text| adapter::Config { text, origin, base_dir: PathBuf::from(base_dir) })
}

/// POT–GPD or BM–GEV fit; returns `(json, names, draws, chain, iteration, warnings)`.
#[pyfunction]
#[pyo3(signature = (values, method, threshold, min_exceedances, block_size, decluster, prior,
    prior_scale, prior_mu, prior_sigma, prior_xi, chains, iterations, burn_in, thin, seed,
    periods, per_period, bootstrap))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn fit<'py>(
    py: Python<'py>,
    values: PyReadonlyArray1<'py, f64>,
    method: String,
    threshold: Option<String>,
    min_exceedances: usize,
    block_size: Option<i64>,
    decluster: Option<i64>,
    prior: String,
    prior_scale: f64,
    prior_mu: Option<[f64; 2]>,
    prior_sigma: Option<[f64; 2]>,
    prior_xi: Option<[f64; 2]>,
    chains: usize,
    iterations: usize,
    burn_in: usize,
    thin: usize,
    seed: u64,
    periods: Vec<f64>,
    per_period: Option<f64>,
    bootstrap: usize,
) -> PyResult<(
    String,
    Vec<&'static str>,
    Vec<Bound<'py, PyArray1<f64>>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Vec<String>,
)> {
    let data = values.as_array().to_vec();
    let args = adapter::FitArgs {
        method,
        threshold,
        min_exceedances,
        block_size,
        decluster,
        prior,
        prior_scale,
        prior_mu,
        prior_sigma,
        prior_xi,
        chains,
        iterations,
        burn_in,
        thin,
        seed,
        periods,
        per_period,
        bootstrap,
    };
    let out = compute(py, || adapter::fit(&data, &args))?;
    let draws = out.draws.into_iter().map(|d| array(py, d)).collect();
    Ok((
        out.json,
        out.names,
        draws,
        PyArray1::from_vec(py, out.chain),
        PyArray1::from_vec(py, out.iteration),
        out.warnings,
    ))
}

/// `daf evt params gpd`; returns the JSON.
#[pyfunction]
fn evt_gpd(
    py: Python<'_>,
    threshold: f64,
    sigma: f64,
    xi: f64,
    rate: f64,
    per_period: f64,
    periods: Vec<f64>,
) -> PyResult<String> {
    let p = adapter::EvtParams::Gpd { threshold, sigma, xi, rate, per_period, periods };
    compute(py, || adapter::evt_params(&p))
}

/// `daf evt params gev`; returns the JSON.
#[pyfunction]
fn evt_gev(py: Python<'_>, mu: f64, sigma: f64, xi: f64, periods: Vec<f64>) -> PyResult<String> {
    let p = adapter::EvtParams::Gev { mu, sigma, xi, periods };
    compute(py, || adapter::evt_params(&p))
}

/// `daf roughness`; returns `(x_m, left_m, right_m, gd_n0_m3, band_sigma_m)`.
#[pyfunction]
#[pyo3(signature = (road_class, length, dx, x_start, seed, tracks, waviness, gd_n0, wheel_gauge,
    n_min, n_max, patch_length))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn roughness<'py>(
    py: Python<'py>,
    road_class: String,
    length: f64,
    dx: f64,
    x_start: f64,
    seed: u64,
    tracks: String,
    waviness: f64,
    gd_n0: Option<f64>,
    wheel_gauge: Option<f64>,
    n_min: Option<f64>,
    n_max: Option<f64>,
    patch_length: Option<f64>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    f64,
    f64,
)> {
    let a = adapter::RoughnessArgs {
        class: road_class,
        gd_n0,
        waviness,
        length,
        dx,
        x_start,
        seed,
        tracks,
        wheel_gauge,
        n_min,
        n_max,
        patch_length,
    };
    let p = compute(py, || adapter::roughness(&a))?;
    Ok((array(py, p.x_m), array(py, p.left_m), array(py, p.right_m), p.gd_n0_m3, p.band_sigma_m))
}

/// `daf pass`; returns `(summary_json, [(column, values)], warnings)`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn crossing<'py>(
    py: Python<'py>,
    text: String,
    origin: String,
    base_dir: String,
) -> PyResult<(String, Vec<(String, Bound<'py, PyArray1<f64>>)>, Vec<String>)> {
    let c = config(Some(text), origin, base_dir).expect("text given");
    let out = compute(py, || adapter::crossing(&c))?;
    let columns = out.columns.into_iter().map(|(n, v)| (n, array(py, v))).collect();
    Ok((out.summary_json, columns, out.warnings))
}

/// `daf run`; returns `(samples: {column: values}, fits_json, manifest_json, scenario_toml,
/// warnings)`, the sample columns in `samples.csv` order.
#[pyfunction]
#[pyo3(signature = (text, origin, base_dir, samples, seed, out, force, progress))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn run<'py>(
    py: Python<'py>,
    text: Option<String>,
    origin: String,
    base_dir: String,
    samples: Option<usize>,
    seed: Option<u64>,
    out: Option<String>,
    force: bool,
    progress: bool,
) -> PyResult<(Bound<'py, PyDict>, String, String, String, Vec<String>)> {
    let a = adapter::RunArgs {
        config: config(text, origin, base_dir),
        samples,
        seed,
        out: out.map(PathBuf::from),
        force,
        progress,
    };
    let study = compute(py, || adapter::run(&a))?;
    let mut cols = adapter::sample_columns(&study.rows);
    let dict = PyDict::new(py);
    for name in adapter::sample_header() {
        if let Some(v) = cols.floats.remove(name) {
            dict.set_item(name, array(py, v))?;
        } else if let Some(v) = cols.ints.remove(name) {
            dict.set_item(name, PyArray1::from_vec(py, v))?;
        } else if let Some(v) = cols.text.remove(name) {
            dict.set_item(name, PyList::new(py, v)?)?;
        } else if name == "governing" {
            dict.set_item(name, PyArray1::from_vec(py, std::mem::take(&mut cols.governing)))?;
        } else {
            return Err(DafError::new_err(format!("internal error: no column {name}")));
        }
    }
    Ok((dict, study.fits_json, study.manifest_json, study.scenario_toml, study.warnings))
}

/// The default scenario (`daf config default`).
#[pyfunction]
fn default_config() -> &'static str {
    adapter::default_config()
}

/// The native module `daf._daf`.
#[pymodule]
fn _daf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DafError", m.py().get_type::<DafError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(evt_gpd, m)?)?;
    m.add_function(wrap_pyfunction!(evt_gev, m)?)?;
    m.add_function(wrap_pyfunction!(roughness, m)?)?;
    m.add_function(wrap_pyfunction!(crossing, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    Ok(())
}
