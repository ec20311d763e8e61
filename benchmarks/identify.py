"""`fts identify` performance and accuracy benchmarks (issues #9 and 14).

- A 1-million-sample 3-column CSV -> plant.json <= 5 s wall (10 million with --big).
- 40 poles on a 40th-order synthetic system <= 10 s.
- All 9 CubeSpec FSM channels at 100 and 300 mV with defaults (--order auto): held-out
  test-FRF NRMSE against the best fixed-order fit of the same code (<= 1.2x) and against
  scikit-rf's VectorFitting at the same order (never worse by more than 0.5 points).
- The FSM 1->1 fit at 18-24 poles against scikit-rf's VectorFitting, timed in one run.

scikit-rf is a benchmark-only dependency (pip install scikit-rf).
- Issue 23 (--whole): the whole command at 20 and 28 poles against scikit-rf at the same
  order on a mirror channel (<= 2x), and the defaults on that 3840-line FRF (<= 5 s).

Run: python benchmarks/identify.py [--big] [--channels] [--whole]
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FSM = ROOT.parent / "shared" / "data" / "fsm"
sys.path.insert(0, str(ROOT))


def _sweep_csv(path: Path, n: int) -> None:
    from fts_tool.artefacts import load_artefact
    from fts_tool.ident.measure import simulate_plant_measurement
    from fts_tool.sim import chirp

    fs = 50e3
    plant = load_artefact(ROOT / "examples" / "fts_zhu2019" / "plant.json", "plant")
    t, u = chirp(10, 5000, n / fs, fs, 1.0)
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.005, noise_relative=True)
    with open(path, "w") as fh:
        fh.write("t,u,y\n")
        np.savetxt(fh, np.column_stack([t, u, y]), delimiter=",", fmt="%.9g")


def _run(csv: Path, out: Path) -> tuple[float, float]:
    cmd = [sys.executable, "-m", "fts_tool", "identify", str(csv), "--fmin", "10", "--fmax",
           "5000", "-q", "-o", str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024**2  # GiB (Linux KiB)
    return wall, peak


def channel_frf(u: np.ndarray, y: np.ndarray, out: int, inp: int, groups: int,
                floor_db: float = 80.0) -> tuple[np.ndarray, np.ndarray]:
    """G_out,in from the MIMO multisine groups (3 realisations each), lines <= 3000 Hz with
    input power within ``floor_db`` of the largest (80 dB keeps the unexcited 3000 Hz line,
    as a user's FRF export would; the test FRF is scored on the excited lines, 40 dB)."""
    from fts_tool.ident.frf import mimo_periodic_frf

    res = [mimo_periodic_frf(u[:, :, 3 * g:3 * g + 3], y[:, :, 3 * g:3 * g + 3], 6400.0,
                             floor_db=floor_db) for g in range(groups)]
    common = res[0][0]
    for f, _ in res[1:]:
        common = np.intersect1d(common, f)
    g = np.mean([G[np.isin(f, common), out, inp] for f, G in res], axis=0)
    keep = common <= 3000
    return common[keep], g[keep]


def _nrmse(h: np.ndarray, m: np.ndarray) -> float:
    return float(np.linalg.norm(h - m) / np.linalg.norm(h))


def _skrf(f: np.ndarray, h: np.ndarray, pairs: int) -> tuple[float, np.ndarray] | None:
    try:
        import skrf
        from skrf.vectorFitting import VectorFitting
    except ImportError:
        return None
    nw = skrf.Network(frequency=skrf.Frequency.from_f(f, unit="hz"), s=h.reshape(-1, 1, 1))
    vf = VectorFitting(nw)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vf.vector_fit(n_poles_real=0, n_poles_cmplx=pairs)
    return time.perf_counter() - t0, vf


def channels() -> None:
    """The 9-channel / 2-level table (acceptance 2 of issue 14)."""
    from fts_tool.ident.frf import EXCITED_DB
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import FrfTable
    from fts_tool.systems import model_tf

    print("level ch   auto poles  test(auto)  best fixed (poles)  ratio  skrf@auto  diff")
    for level in ("100mV", "300mV"):
        d = FSM / "data"
        u, y = np.load(d / f"u_{level}_train.npy"), np.load(d / f"y_{level}_train.npy")
        ut, yt = np.load(d / f"u_{level}_test.npy"), np.load(d / f"y_{level}_test.npy")
        for o in range(3):
            for i in range(3):
                f, h = channel_frf(u, y, o, i, 2)
                ft, ht = channel_frf(ut, yt, o, i, 1, floor_db=EXCITED_DB)
                auto = identify(FrfTable(f, h), IdentifyOptions(model="rational",
                                                                order_auto=True))
                n = len(model_tf(auto.artefact.model).poles)
                e_auto = _nrmse(ht, model_tf(auto.artefact.model).response_hz(ft))
                fixed = {}
                for n_p in range(8, 41, 4):
                    r = identify(FrfTable(f, h), IdentifyOptions(model="rational",
                                                                 n_poles=n_p,
                                                                 estimate_delay=False))
                    fixed[n_p] = _nrmse(ht, model_tf(r.artefact.model).response_hz(ft))
                best = min(fixed, key=lambda k: fixed[k])
                sk = _skrf(f, h, max(n // 2, 1))
                e_sk = _nrmse(ht, sk[1].get_model_response(0, 0, ft)) if sk else float("nan")
                print(f"{level} {o + 1}->{i + 1}  {n:4d}       {100 * e_auto:6.2f} %   "
                      f"{100 * fixed[best]:6.2f} % ({best:2d})     {e_auto / fixed[best]:.2f}"
                      f"   {100 * e_sk:6.2f} %  {100 * (e_auto - e_sk):+.2f}")


def forty_poles() -> None:
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.ident.rational import eval_zpk
    from fts_tool.io import FrfTable
    from tests.ident.test_trust import _forty

    z, p = _forty()
    f = np.linspace(20, 8000, 4000)
    h = eval_zpk(z, p, 1e3, 2j * np.pi * f)
    t0 = time.perf_counter()
    r = identify(FrfTable(f, h), IdentifyOptions(model="rational", n_poles=40, n_zeros=38,
                                                 estimate_delay=False))
    print(f"40 poles / 38 zeros on a 40th-order system: {time.perf_counter() - t0:.2f} s, "
          f"NRMSE {r.artefact.fit.nrmse:.2e} (budget 10 s)")


def fsm_comparison() -> None:
    from fts_tool.ident.vectfit import vector_fit

    d = FSM / "data"
    f, h = channel_frf(np.load(d / "u_100mV_train.npy"), np.load(d / "y_100mV_train.npy"),
                       0, 0, 2)
    for pairs in (9, 10, 12):
        t0 = time.perf_counter()
        fit = vector_fit(f, h, n_pairs=pairs, proper=True)
        t_fts = time.perf_counter() - t0
        sk = _skrf(f, h, pairs)
        if sk is None:
            print("scikit-rf not installed (pip install scikit-rf) — comparison skipped")
            return
        e_sk = _nrmse(h, sk[1].get_model_response(0, 0, f))
        print(f"FSM 1->1, {2 * pairs} poles, {f.size} lines: fts NRMSE "
              f"{100 * fit.quality.nrmse:.3f} % in {t_fts:.2f} s; scikit-rf {100 * e_sk:.3f} % "
              f"in {sk[0]:.2f} s; time ratio fts/skrf {t_fts / sk[0]:.2f}")


def whole_command() -> None:
    """Issue 23's speed criteria: `fts identify` as a command (a fresh process: start-up,
    reading, screening, the fit, the support rules, the artefact) at a given order against
    scikit-rf's vector_fit at the same order on the same mirror channel; and the defaults
    (no option) on that 3840-line FRF (budget 5 s)."""
    d = FSM / "data"
    f, h = channel_frf(np.load(d / "u_100mV_train.npy"), np.load(d / "y_100mV_train.npy"),
                       0, 0, 2)
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "frf.csv"
        np.savetxt(csv, np.column_stack([f, h.real, h.imag]), delimiter=",",
                   header="freq_hz,re,im", comments="")
        for poles in (20, 28):
            cmd = [sys.executable, "-m", "fts_tool", "identify", str(csv), "--model",
                   "rational", "--poles", str(poles), "-q", "-o", str(Path(tmp) / "p.json")]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=False)
            wall = time.perf_counter() - t0
            sk = _skrf(f, h, poles // 2)
            ratio = "" if sk is None else f"; scikit-rf {sk[0]:.2f} s, ratio {wall / sk[0]:.2f}"
            print(f"fts identify --poles {poles}, {f.size} lines, whole command {wall:.2f} s"
                  f"{ratio} (budget 2x)")
        cmd = [sys.executable, "-m", "fts_tool", "identify", str(csv), "-q", "-o",
               str(Path(tmp) / "p.json")]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=False)
        print(f"fts identify (defaults), {f.size} lines, whole command "
              f"{time.perf_counter() - t0:.2f} s (budget 5 s)")


def main() -> None:
    if "--whole" in sys.argv:
        whole_command()
        return
    sizes = [1_000_000] + ([10_000_000] if "--big" in sys.argv else [])
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            csv = Path(tmp) / f"sweep_{n}.csv"
            _sweep_csv(csv, n)
            wall, peak = _run(csv, Path(tmp) / "plant.json")
            budget = 5 if n == 1_000_000 else 30
            print(f"identify {n / 1e6:.0f} M samples ({csv.stat().st_size / 1e6:.0f} MB CSV): "
                  f"{wall:6.2f} s (budget {budget} s), peak RSS {peak:.2f} GiB")
            csv.unlink()
    forty_poles()
    if not FSM.exists():
        print("FSM data absent: skipping the FSM benchmarks")
        return
    fsm_comparison()
    if "--channels" in sys.argv:
        channels()


if __name__ == "__main__":
    main()
