"""`--workers` (issue 27, item 7): wall time of each distributed path with 1 process, 2 local
processes and a local Dask cluster (2 worker processes, 1 thread each, over TCP), and a check
that the three give the same results.

Paths: the DE (40 generations), the tolerance Monte-Carlo (500 and 10000 samples), the
Pareto set (16384 Sobol candidates and the dominance filter), the FE check of the optimum and
3 Pareto designs (`--pareto 3 --check-fe`), and verify's Monte-Carlo (200 samples) on
examples/fts_zhu2019's plant with the controller `fts tune` gives it. The times are of the
library calls behind the commands, so the cluster's start-up is not counted but connecting to
it is. Results are compared without the wall times they record (`seconds` of the FE meshes).
The machine's cores are shared: the load average is printed beside the figures.

Run: python benchmarks/workers.py [--quick]   (--quick: no FE, a smaller Pareto sample)
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "fts_zhu2019" / "plant.json"


def _strip(value: Any) -> Any:
    """Results without the wall times they carry (compared across the three runs)."""
    from pydantic import BaseModel

    if isinstance(value, BaseModel):
        return _strip(value.model_dump())
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in ("seconds", "wall_s")}
    if isinstance(value, list | tuple):
        return [_strip(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return _strip({k: getattr(value, k) for k in value.__dataclass_fields__
                       if k not in ("performance", "mesh", "mode_shape")})
    return value


def timed(fn: Callable[[Any], Any], workers: list[Any]) -> tuple[list[float], bool]:
    times, results = [], []
    for w in workers:
        t0 = time.perf_counter()
        results.append(_strip(fn(w)))
        times.append(time.perf_counter() - t0)
    return times, all(r == results[0] for r in results[1:])


def main() -> None:
    quick = "--quick" in sys.argv
    from distributed import LocalCluster

    from fts_tool import load_artefact
    from fts_tool.mechanism.optimize import (
        OptimizeConfig,
        fe_checks,
        optimize_design,
        pareto_designs,
        tolerance_study,
    )
    from fts_tool.tuning.pid import tune_pid
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.run import check

    cfg = OptimizeConfig()
    plant = load_artefact(PLANT, "plant")
    controller = tune_pid(plant).artefact
    pareto_samples = 2**12 if quick else 2**14
    front = [p.design.model_dump() for p in pareto_designs(cfg, 3, samples=pareto_samples)]
    paths: list[tuple[str, Callable[[Any], Any]]] = [
        ("DE, 40 generations (popsize 15)",
         lambda w: optimize_design(cfg, maxiter=40, tol=0, workers=w)),
        ("tolerance Monte-Carlo, 500 samples",
         lambda w: tolerance_study(cfg, cfg.design, 1e-5, workers=w)),
        ("tolerance Monte-Carlo, 10000 samples",
         lambda w: tolerance_study(cfg, cfg.design, 1e-5, samples=10_000, workers=w)),
        (f"Pareto set, {pareto_samples} candidates",
         lambda w: pareto_designs(cfg, 20, samples=pareto_samples, workers=w)),
        ("verify Monte-Carlo, 200 samples",
         lambda w: check(plant, controller, options=VerifyOptions(monte_carlo=200),
                         workers=w).artefact),
    ]
    if not quick:
        paths.insert(4, ("FE check, optimum + 3 Pareto designs",
                         lambda w: fe_checks(cfg, [cfg.design, *front], workers=w)))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, protocol="tcp://",
                      host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster:
        address = cluster.scheduler_address
        # a first connection, so that the workers have imported fts before the timing
        from distributed import Client

        with Client(address) as client:
            client.run(lambda: __import__("fts_tool.verify.run"))
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
              f"Dask: {address} (2 worker processes x 1 thread)")
        for name, fn in paths:
            (t1, t2, td), same = timed(fn, [1, 2, address])
            print(f"{name:<40}: 1 process {t1:6.2f} s, 2 processes {t2:6.2f} s "
                  f"(x{t1 / t2:.2f}), Dask {td:6.2f} s (x{t1 / td:.2f}); "
                  f"{'same results' if same else 'RESULTS DIFFER'}")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
