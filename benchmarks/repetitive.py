"""Repetitive control performance (issue 26 budgets: design and check <= 2 s for a 500-sample
period; verify of 100 revolutions <= 10 s).

On the FTS paper's rig (Eq. 19, fts's default design, 50 kHz, 12 % hysteresis):

- design + check: ``design_repetitive`` at 100 Hz (N = 500), the Q cut-off searched (the
  default), the condition on the model's dense grid; best of three in one process (the
  imports and the PID design excluded), and also with the plant's FRF as a second check;
- verify: ``check`` of the periodic scenario, 100 revolutions of the 5 um, 100 Hz sine, the
  loop without and with the repetitive controller (two simulations of 50 000 samples), in
  the library and as ``fts verify`` (wall, CPU), and the same for a 10-harmonic reference.

Run: python benchmarks/repetitive.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from verify import timed  # benchmarks/verify.py: this script's directory is on sys.path

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "fts_zhu2019" / "plant.json"


def best(fn, n: int = 3) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    from fts_tool.artefacts import dumps_artefact, load_artefact, parse_artefact
    from fts_tool.tuning.pid import tune_pid
    from fts_tool.tuning.repetitive import design_repetitive
    from fts_tool.verify import check
    from fts_tool.verify.common import VerifyOptions

    plant = load_artefact(PLANT)
    c = tune_pid(plant).artefact
    rows = []
    t_design = best(lambda: design_repetitive(c, plant, repetitive_hz=100.0))
    rows.append(("design + check, N = 500, model", t_design, "budget 2 s"))
    # the same plant with a measured FRF (2000 lines to 5 kHz): a second check
    f = np.geomspace(10, 5000, 2000)
    w0 = 2 * np.pi * 3215.0
    s = 2j * np.pi * f
    h = 1.1013e-6 * w0**2 / ((1 + 1.5e-4 * s) * (s**2 + 2 * 0.008 * w0 * s + w0**2))
    with_frf = parse_artefact({**plant.model_dump(by_alias=True, exclude_none=True),
                               "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(),
                                       "im": h.imag.tolist()}}, "plant")
    t_frf = best(lambda: design_repetitive(c, with_frf, repetitive_hz=100.0))
    rows.append(("design + check, N = 500, model + FRF", t_frf, "budget 2 s"))
    rc = design_repetitive(c, plant, repetitive_hz=100.0).artefact
    for harmonics in (1, 10):
        opts = VerifyOptions(scenarios=("periodic",), revolutions=100, harmonics=harmonics)
        t0 = time.perf_counter()
        res = check(plant, rc, options=opts)
        wall = time.perf_counter() - t0
        m = res.artefact.metrics.periodic
        rows.append((f"check, 100 revolutions, {harmonics} harmonic(s)", wall,
                     f"budget 10 s; {m['pid+ff+dob'].max_abs_error_m * 1e9:.1f} nm -> "
                     f"{m['pid+ff+dob+rc'].max_abs_error_m * 1e9:.2f} nm"))
    with tempfile.TemporaryDirectory() as tmp:
        cfile = Path(tmp) / "c.json"
        cfile.write_text(dumps_artefact(rc))
        wall, cpu = timed([sys.executable, "-m", "fts_tool", "verify", str(PLANT), str(cfile),
                           "--scenario", "periodic", "-q", "-o", str(Path(tmp) / "r.json")])
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for name, t, note in rows:
        print(f"{name:<44}: {t:6.2f} s  {note}")
    print(f"{'fts verify --scenario periodic (100 rev)':<44}: {wall:6.2f} s wall, {cpu:.2f} s "
          "CPU  budget 10 s")


if __name__ == "__main__":
    main()
