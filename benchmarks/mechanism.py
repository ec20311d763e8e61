"""Mechanism model performance (issue #6 budget: one design <= 1 ms, a batch of 1000 <= 0.5 s,
the default optimisation <= 30 s wall on this 2-core machine).

Run: python benchmarks/mechanism.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from fts_tool.mechanism.optimize import OptimizeConfig, optimize_design
from fts_tool.mechanism.performance import evaluate


def main() -> None:
    cfg = OptimizeConfig()
    mech = cfg.mechanism()
    evaluate(mech, cfg.design)
    singles = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(100):
            evaluate(mech, cfg.design)
        singles.append((time.perf_counter() - t0) / 100)
    batch = {k: np.full(1000, v) * np.linspace(0.95, 1.05, 1000) for k, v in cfg.design.items()}
    evaluate(mech, batch)
    t0 = time.perf_counter()
    evaluate(mech, batch)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = optimize_design(cfg, seed=0)
    t_opt = time.perf_counter() - t0
    print(f"one design (median of 5 x 100) : {statistics.median(singles) * 1e3:7.3f} ms "
          "(budget 1 ms)")
    print(f"batch of 1000 designs          : {t_batch:7.3f} s  (budget 0.5 s)")
    print(f"default optimisation           : {t_opt:7.2f} s  (budget 30 s), {res.generations} "
          f"generations, {res.evaluations} evaluations, O = {res.objective:.4f}")


if __name__ == "__main__":
    main()
