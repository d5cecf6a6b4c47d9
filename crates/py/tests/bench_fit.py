"""Timing of the Python package (not a test: pytest collects only test_*.py).

    python crates/py/tests/bench_fit.py [runs]

Prints, for `daf.fit` of the 200 values of crates/evt/benches/data/study_like_200.csv (the
CLI benchmark's data) at threshold q0.8 (40 exceedances), 4 chains × 20 000 iterations: the wall
time from Python (list → array conversion, the call, the JSON parsed into the result and its
numpy draws) and the process CPU time, fastest and median of `runs`; the native call alone; and
the wall time of `import daf` in fresh interpreters. Results go to docs/performance.md.
"""

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

DATA = Path(__file__).resolve().parents[3] / "crates" / "evt" / "benches" / "data" / "study_like_200.csv"


def import_time(runs: int) -> list:
    code = "import time; t = time.perf_counter(); import daf; print(time.perf_counter() - t)"
    out = []
    for _ in range(runs):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        out.append(float(r.stdout))
    return out


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    import warnings

    import daf
    from daf import _daf

    warnings.simplefilter("ignore")  # the data's ξ̂ < −0.5 warning, once per call

    lines = DATA.read_text().split()
    values = [float(v) for v in lines[1:]]  # a plain list: the conversion is timed too
    assert len(values) == 200
    daf.fit(values)  # warm-up (thread pool, page faults)
    wall, cpu, native = [], [], []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        r = daf.fit(values, "q0.8", chains=4, iterations=20_000)
        _ = r.posterior.sigma, r.return_levels
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    import numpy as np

    a = np.asarray(values)
    for _ in range(runs):
        t0 = time.perf_counter()
        _daf.fit(a, "pot", "q0.8", 20, None, None, "mle", 1.0, None, None, None, 4, 20_000,
                 5_000, 1, 1, [25.0, 50.0, 75.0, 100.0], None, 0)
        native.append(time.perf_counter() - t0)
    imp = import_time(max(5, runs // 4))

    def row(name, xs):
        print(f"{name:42} fastest {min(xs) * 1e3:7.1f} ms   median {statistics.median(xs) * 1e3:7.1f} ms")

    print(f"n_exceed = {r.n_exceed}, draws = {len(r.posterior.sigma)}, runs = {runs}, "
          f"cores = {os.cpu_count()}, load average = {os.getloadavg()[0]:.1f}")
    row("daf.fit, wall (conversions included)", wall)
    row("daf.fit, process CPU (all threads)", cpu)
    row("native call alone, wall", native)
    row("import daf (fresh interpreter), wall", imp)


if __name__ == "__main__":
    main()
