"""`fts identify` defaults on every real data set in ../shared/data (issue 23).

For each set, the model `identify` writes with no modelling option is scored on held-out data
by this script's own numpy code, beside the best fixed order of the same code
(`model="rational", n_poles=n`, n = 2 ... 40) scored the same way:

- CubeSpec FSM (fine steering mirror), 100/200/300 mV, each of the 9 channels given as an
  FRF (the train record's MIMO estimate G = Y U^-1): held out, the test record's FRF on its
  excited lines.
- DaISy robot arm (one period of a multisine, 1024 samples): the tool is given the even
  lines of the record's DFT ratio as an FRF; held out, the odd lines.
- Motor bench (KU Leuven, FdiTools data), Schroeder multisine A, current -> motor angle and
  current -> load angle, as time series (20 periods): held out, record B's FRF (a random
  odd-odd multisine) on the lines its reference current excites (its measured current
  also carries distortion 20-40 dB down on the other lines).

Reported per case, in two metrics computed here (the plain NRMSE, and the NRMSE weighted by
the inverse smoothed magnitude that identify chooses on): the default's held-out error, the
best fixed order's, their ratio (acceptance: <= 1.2), the default's structure, poles,
delay, and the poles and zeros whose -3 dB bandwidth is below the line spacing that the raw
data do not show as a peak or a dip (acceptance: none), and the wall time of the default.

- DaISy CD-player arm (2 inputs excited together, 2 outputs): fitted on the first half of
  the record, every channel scored on the second half's H1 matrix (scipy's Welch).
- The mirror as a time series (every channel in one run, common poles), each channel
  scored on the test record's FRF.

Run: python benchmarks/identify_defaults.py [--sets daisy,cd,motor,fsm,fsmseries]
     [--levels 100mV,...]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
sys.path.insert(0, str(ROOT))


def nrmse(h: np.ndarray, m: np.ndarray) -> float:
    return float(np.linalg.norm(h - m) / np.linalg.norm(h))


def fsm_frf(level: str, kind: str, out: int, inp: int, floor_db: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """G_out,in by numpy alone: per group of 3 orthogonal experiments, last period,
    G = Y U^-1 per line; groups averaged; lines <= 3000 Hz."""
    d = DATA / "fsm" / "data"
    u, y = np.load(d / f"u_{level}_{kind}.npy"), np.load(d / f"y_{level}_{kind}.npy")
    f = np.fft.rfftfreq(u.shape[0], 1 / 6400.0)
    gs, keep_all = [], None
    for g in range(u.shape[2] // 3):
        U = np.fft.rfft(u[:, :, 3 * g:3 * g + 3, -1], axis=0)
        Y = np.fft.rfft(y[:, :, 3 * g:3 * g + 3, -1], axis=0)
        p = np.sum(np.abs(U) ** 2, axis=(1, 2))
        keep = p > 10 ** (-floor_db / 10) * p.max()
        keep[0] = False
        G = np.full((f.size, 3, 3), np.nan, complex)
        G[keep] = np.einsum("koe,kei->koi", Y[keep], np.linalg.inv(U[keep]))
        gs.append(G[:, out, inp])
        keep_all = keep if keep_all is None else keep_all & keep
    h = np.mean(gs, axis=0)
    sel = keep_all & (f <= 3000)
    return f[sel], h[sel]


def periodic_frf(u: np.ndarray, y: np.ndarray, period: int, skip: int) -> tuple[np.ndarray, ...]:
    """Mean over periods of Y / mean U at the excited lines, by numpy alone: within 40 dB of
    the largest line and, with several periods, the input's periodic part 20 dB above the
    noise of its mean (a measured input carries noise on every line)."""
    n = u.size // period
    Up = np.fft.rfft(u[skip * period:n * period].reshape(n - skip, period), axis=1)
    U = Up.mean(0)
    Y = np.fft.rfft(y[skip * period:n * period].reshape(n - skip, period), axis=1).mean(0)
    k = np.arange(U.size)
    exc = (np.abs(U) >= 1e-2 * np.abs(U[1:]).max()) & (k > 0)
    if n - skip >= 2:
        noise = np.sum(np.abs(Up - U) ** 2, axis=0) / (n - skip - 1) / (n - skip)
        exc &= np.abs(U) ** 2 >= 100 * noise
    return k[exc], Y[exc] / U[exc]


def _narrow(tf, df: float, f: np.ndarray | None = None, h: np.ndarray | None = None) -> int:
    """Complex poles and zeros whose -3 dB bandwidth is below the line spacing ``df`` and
    that the raw data do not show: no local maximum of |H| (a pole) or minimum (a zero) at
    the two lines nearest to them. Without the data, every narrow one."""
    count = 0
    for kind, roots in (("pole", tf.poles), ("zero", tf.zeros)):
        for r in roots[roots.imag > 0]:
            if abs(r.real) / np.pi >= df:
                continue
            if f is None or h is None:
                count += 1
                continue
            mag = np.abs(h)
            k = int(np.searchsorted(f, r.imag / (2 * np.pi)))
            shown = False
            for i in (k - 1, k):
                if 0 < i < mag.size - 1:
                    peak = mag[i] > max(mag[i - 1], mag[i + 1])
                    dip = mag[i] < min(mag[i - 1], mag[i + 1])
                    shown |= peak if kind == "pole" else dip
            count += not shown
    return count


def rel_nrmse(h: np.ndarray, m: np.ndarray) -> float:
    """NRMSE weighted by 1/|H| smoothed (running median over 1 % of the lines), floored at a
    tenth of its median: a relative error (every decade of the response alike), written
    here from its definition, independently of fts."""
    from scipy.ndimage import median_filter

    mag = np.abs(h)
    size = max(5, mag.size // 100) | 1
    sm = median_filter(mag, size=min(size, mag.size), mode="nearest")
    w = 1 / np.maximum(sm, 0.1 * np.median(sm))
    return float(np.linalg.norm(w * (h - m)) / np.linalg.norm(w * h))


def _score(result, f_val: np.ndarray, h_val: np.ndarray) -> tuple[float, float]:
    from fts_tool.systems import model_tf

    m = model_tf(result.artefact.model).response_hz(f_val)
    return nrmse(h_val, m), rel_nrmse(h_val, m)


def _row(name: str, data, f_val: np.ndarray, h_val: np.ndarray, df: float,
         orders: range, quiet: bool = False) -> dict:
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.systems import model_tf

    t0 = time.perf_counter()
    auto = identify(data)
    wall = time.perf_counter() - t0
    tf = model_tf(auto.artefact.model)
    e_auto, r_auto = _score(auto, f_val, h_val)
    fixed, fixed_rel = {}, {}
    for n in orders:
        try:
            r = identify(data, IdentifyOptions(model="rational", n_poles=n))
        except Exception as err:  # noqa: BLE001 (a failed fixed order is just not a candidate)
            print(f"  {name}: {n} poles failed: {err}", file=sys.stderr)
            continue
        fixed[n], fixed_rel[n] = _score(r, f_val, h_val)
    best = min(fixed, key=fixed.get)
    best_rel = min(fixed_rel, key=fixed_rel.get)
    fit = auto.artefact.fit
    row = {"case": name, "default": e_auto, "best_fixed": fixed[best], "best_order": best,
           "ratio": e_auto / fixed[best], "default_rel": r_auto,
           "best_fixed_rel": fixed_rel[best_rel], "best_order_rel": best_rel,
           "ratio_rel": r_auto / fixed_rel[best_rel], "fixed": fixed, "fixed_rel": fixed_rel,
           "structure": auto.artefact.model.structure,
           "poles": len(tf.poles), "delay_us": auto.artefact.model.delay_s * 1e6,
           "narrow": _narrow(tf, df, np.asarray(data.freq_hz) if hasattr(data, "freq_hz")
                             else np.asarray(auto.artefact.frf.freq_hz),
                             np.asarray(data.h) if hasattr(data, "h") else
                             np.asarray(auto.artefact.frf.re) + 1j *
                             np.asarray(auto.artefact.frf.im)),
           "flags": len(fit.flags), "wall_s": wall,
           "reported": fit.validation_nrmse}
    if not quiet:
        _print(row)
    return row


def _print(row: dict) -> None:
    print(f"{row['case']:26s} plain: default {100 * row['default']:6.2f} % best fixed "
          f"{100 * row['best_fixed']:6.2f} % ({row['best_order']:2d}) ratio {row['ratio']:.2f} | "
          f"relative: {100 * row['default_rel']:6.2f} % vs {100 * row['best_fixed_rel']:6.2f} "
          f"% ({row['best_order_rel']:2d}) ratio {row['ratio_rel']:.2f} | "
          f"{row['structure']:8s} {row['poles']:2d} poles delay {row['delay_us']:7.1f} us "
          f"narrow {row['narrow']} flags {row['flags']} {row['wall_s']:5.1f} s", flush=True)


def fsm(levels: list[str]) -> list[dict]:
    from fts_tool.io import FrfTable

    rows = []
    for level in levels:
        for o in range(3):
            for i in range(3):
                f, h = fsm_frf(level, "train", o, i, 80.0)
                ft, ht = fsm_frf(level, "test", o, i, 40.0)
                rows.append(_row(f"fsm {level} {o + 1}<-{i + 1}", FrfTable(f, h), ft, ht,
                                 float(np.median(np.diff(f))), range(8, 41, 4)))
    return rows


def daisy() -> list[dict]:
    """Two folds: the tool is given every other odd line of the record's DFT ratio as an
    FRF and scored on the others, and the other way round; the figures are the folds'
    means (one record has no other to hold out, and one fold's best of 10 orders is luck:
    the resonances are narrower than the lines)."""
    from fts_tool.io import FrfTable

    d = np.loadtxt(DATA / "daisy" / "robot_arm.csv", delimiter=",", skiprows=1)
    k, h = periodic_frf(d[:, 0], d[:, 1], d.shape[0], 0)
    odd = k % 2 == 1  # an odd multisine: the even lines are the measured input's distortion
    k, h = k[odd], h[odd]
    f = k / d.shape[0]  # cycles per sample (fs = 1)
    folds = [_row(f"daisy robot arm fold {i + 1}", FrfTable(f[a], h[a]), f[b], h[b],
                  2 * float(np.median(np.diff(f))), range(2, 21, 2), quiet=True)
             for i, (a, b) in enumerate(((slice(0, None, 2), slice(1, None, 2)),
                                         (slice(1, None, 2), slice(0, None, 2))))]
    row = {"case": "daisy robot arm (2 folds)"}
    for key in ("default", "default_rel", "wall_s"):
        row[key] = float(np.mean([r[key] for r in folds]))
    for key in ("fixed", "fixed_rel"):
        orders = set(folds[0][key]) & set(folds[1][key])
        mean = {n: np.mean([r[key][n] for r in folds]) for n in orders}
        best = min(mean, key=mean.get)
        row["best_" + key] = float(mean[best])
        row["best_order" + ("_rel" if key.endswith("rel") else "")] = best
    row["ratio"] = row["default"] / row["best_fixed"]
    row["ratio_rel"] = row["default_rel"] / row["best_fixed_rel"]
    for key in ("narrow", "flags"):
        row[key] = max(r[key] for r in folds)
    row.update(structure=folds[0]["structure"], poles=folds[0]["poles"],
               delay_us=folds[0]["delay_us"], reported=folds[0]["reported"])
    _print(row)
    return [row]


def motor() -> list[dict]:
    from fts_tool.io import TimeSeries

    a = np.load(DATA / "motorbench" / "motorbench_multisineA.npz")
    b = np.load(DATA / "motorbench" / "motorbench_multisineB.npz")
    fs, p = float(a["fs"]), int(a["period_samples"])
    rows = []
    ref = np.abs(np.fft.rfft(b["iq_ref_A"][:p]))
    designed = np.flatnonzero(ref >= 1e-2 * ref[1:].max())  # B's lines, from its reference
    designed = designed[designed > 0]
    for out in ("theta_motor_rad", "theta_load_rad"):
        kb, hb = periodic_frf(b["iq_A"], b[out], p, 1)
        on = np.isin(kb, designed)
        kb, hb = kb[on], hb[on]
        data = TimeSeries(fs, a["iq_A"].astype(float), a[out].astype(float), None, "A", "rad")
        rows.append(_row(f"motor bench {out.split('_')[1]}", data, kb * fs / p, hb, fs / p,
                         range(2, 13, 2)))
    return rows


def _matrix_scores(plant, f_val: np.ndarray, G_val: np.ndarray, outs, ins) -> list[float]:
    """Plain NRMSE of each channel of a multi-channel plant against a held-out FRF matrix."""
    from fts_tool.systems import model_tf

    out = []
    for c in plant.channels:
        o, i = outs.index(c.output), ins.index(c.input)
        h = G_val[:, o, i]
        ok = np.isfinite(h)
        out.append(nrmse(h[ok], model_tf(c.model).response_hz(f_val[ok])))
    return out


def fsm_series(levels: list[str]) -> list[dict]:
    """The mirror as a time series (every channel in one run, common poles): each channel
    scored on the test record's FRF, beside the same code's best fixed order."""
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import read_series

    rows = []
    d = DATA / "fsm" / "data"
    for level in levels:
        data = read_series([d / f"u_{level}_train.npy", d / f"y_{level}_train.npy"],
                           fs=6400.0)
        tests = [fsm_frf(level, "test", o, i, 40.0) for o in range(3) for i in range(3)]
        f_val = tests[0][0]
        G = np.full((f_val.size, 3, 3), np.nan, complex)
        for k, (ft, ht) in enumerate(tests):
            G[np.isin(f_val, ft), k // 3, k % 3] = ht[np.isin(ft, f_val)]
        outs, ins = ("y1", "y2", "y3"), ("u1", "u2", "u3")
        t0 = time.perf_counter()
        auto = identify(data)
        wall = time.perf_counter() - t0
        e_auto = _matrix_scores(auto.artefact, f_val, G, outs, ins)
        fixed = {}
        for n in (24, 32, 40):
            r = identify(data, IdentifyOptions(model="rational", n_poles=n))
            fixed[n] = _matrix_scores(r.artefact, f_val, G, outs, ins)
        best = min(fixed, key=lambda n: float(np.sqrt(np.mean(np.square(fixed[n])))))
        rms = float(np.sqrt(np.mean(np.square(e_auto))))
        rms_best = float(np.sqrt(np.mean(np.square(fixed[best]))))
        n_p = len(auto.artefact.channels[0].model.zpk.poles_re)
        print(f"fsm {level} time series, 9 channels: default RMS {100 * rms:5.2f} % (worst "
              f"{100 * max(e_auto):5.2f} %), best fixed {100 * rms_best:5.2f} % ({best}) ratio "
              f"{rms / rms_best:.2f}; {n_p} common poles; flags "
              f"{len(auto.artefact.fit.flags)}; {wall:5.1f} s", flush=True)
        rows.append({"case": f"fsm {level} series", "default": rms, "best_fixed": rms_best,
                     "ratio": rms / rms_best, "ratio_rel": rms / rms_best, "narrow": 0,
                     "flags": len(auto.artefact.fit.flags), "wall_s": wall})
    return rows


def cd_player() -> list[dict]:
    """DaISy CD-player arm: 2 inputs (noise, excited together), 2 outputs, 2048 samples.
    Fitted on the first half, scored on the second half's H1 matrix (numpy's Welch here)."""
    from scipy.signal import csd

    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import MultiSeries

    raw = np.loadtxt(DATA / "daisy" / "CD_player_arm.csv", delimiter=",", skiprows=1)
    half = raw.shape[0] // 2
    train, test = raw[:half], raw[half:]
    data = MultiSeries(1.0, train[None, :, :2], train[None, :, 2:], ("u1", "u2"), ("y1", "y2"),
                       "V", "m", None)
    f, _ = csd(test[:, 0], test[:, 0], fs=1.0, nperseg=128)
    suu = np.array([[csd(test[:, j], test[:, i], fs=1.0, nperseg=128)[1] for j in range(2)]
                    for i in range(2)])  # suu[i, j] = E[U_i conj(U_j)]
    syu = np.array([[csd(test[:, 2 + o], test[:, i], fs=1.0, nperseg=128)[1]
                     for i in range(2)] for o in range(2)])
    # scipy's csd(x, y) = E[conj(X) Y]: suu[i, j] = csd(u_j, u_i) = E[U_i conj(U_j)] as it
    # is, and syu[o, i] = csd(y_o, u_i) = E[conj(Y_o) U_i], conjugated to E[Y_o conj(U_i)]
    suu = np.transpose(suu, (2, 0, 1))
    syu = np.transpose(syu, (2, 0, 1)).conj()
    G = np.einsum("koi,kij->koj", syu, np.linalg.inv(suu))
    power = np.real(suu[:, 0, 0] + suu[:, 1, 1])
    keep = (f > 0) & (power >= 1e-4 * power.max())  # the inputs are low-pass noise
    f, G = f[keep], G[keep]
    t0 = time.perf_counter()
    auto = identify(data)
    wall = time.perf_counter() - t0
    outs, ins = ("y1", "y2"), ("u1", "u2")
    e_auto = _matrix_scores(auto.artefact, f, G, outs, ins)
    fixed = {}
    for n in range(2, 21, 2):
        try:
            r = identify(data, IdentifyOptions(model="rational", n_poles=n))
        except Exception as err:  # noqa: BLE001
            print(f"  cd player: {n} poles failed: {err}", file=sys.stderr)
            continue
        fixed[n] = float(np.sqrt(np.mean(np.square(_matrix_scores(r.artefact, f, G, outs,
                                                                  ins)))))
    best = min(fixed, key=fixed.get)
    rms = float(np.sqrt(np.mean(np.square(e_auto))))
    n_p = len(auto.artefact.channels[0].model.zpk.poles_re)
    print(f"daisy CD player 2x2: default RMS {100 * rms:5.2f} %, best fixed "
          f"{100 * fixed[best]:5.2f} % ({best}) ratio {rms / fixed[best]:.2f}; {n_p} common "
          f"poles; flags {len(auto.artefact.fit.flags)}; {wall:5.1f} s", flush=True)
    return [{"case": "daisy CD player", "default": rms, "best_fixed": fixed[best],
             "ratio": rms / fixed[best], "ratio_rel": rms / fixed[best], "narrow": 0,
             "flags": len(auto.artefact.fit.flags), "wall_s": wall}]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", default="daisy,cd,motor,fsm,fsmseries")
    ap.add_argument("--levels", default="100mV,200mV,300mV")
    args = ap.parse_args()
    rows = []
    sets = args.sets.split(",")
    if "daisy" in sets:
        rows += daisy()
    if "motor" in sets:
        rows += motor()
    if "cd" in sets:
        rows += cd_player()
    if "fsm" in sets:
        rows += fsm(args.levels.split(","))
    if "fsmseries" in sets:
        rows += fsm_series(args.levels.split(","))
    worst = max(r["ratio"] for r in rows)
    worst_rel = max(r["ratio_rel"] for r in rows)
    print(f"worst ratio {worst:.2f} plain, {worst_rel:.2f} relative (limit 1.2); narrow roots "
          f"{sum(r['narrow'] for r in rows)}; flagged {sum(r['flags'] > 0 for r in rows)} of "
          f"{len(rows)}")


if __name__ == "__main__":
    main()
