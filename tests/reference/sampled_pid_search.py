#!/usr/bin/env python
"""Independent search: which PIDs (FTS paper Eq. 9, optionally times fixed notches) meet
GM / PM / lowest crossover on the *sampled* loop of a plant, and the largest integral gain
among them.

The loop is the one fts exports: the controller discretised by Tustin pre-warped at the
crossover spec, the plant's exact ZOH equivalent (tests/verify/independent.py: a series of
its sections, two augmented matrix exponentials per period). Method:

1. a grid in (kp, kd) signed, log-spaced over six decades around the gains that give
   |L(j w_c)| = 1, and ki over six decades, 3 x 10^4 candidates or so;
2. every candidate's loop on a 6000-point grid (log-spaced, dense around each mode and each
   notch), with slack: lowest crossover >= 0.98 w_c, |PM| >= PM - 2 deg at every gain
   crossover, |log|L|| >= log(GM) - 0.05 at every phase crossing (the Nyquist frequency
   included);
3. the survivors with the largest ki, and a finer grid around the best of them, checked
   exactly: crossings refined with brentq on the loop's closed form (C at the Tustin image of
   e^{j w T}, the plant by a linear solve), stability from the spectral radius of the closed
   loop's state matrix (python-control's interconnection of the Tustin sections and the
   ZOH plant).

Only numpy, scipy and python-control (through tests/verify/independent.py).

Usage:  python tests/reference/sampled_pid_search.py            print the results
        python tests/reference/sampled_pid_search.py --write    and store sampled_pid_search.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from tests.verify.independent import (  # noqa: E402
    closed_loop_matrix,
    exact_zoh,
    frequency_values,
    pid_sections,
    refined_margins,
    sections_ss,
    spectral_radius,
    tustin_controller,
)

TWO_PI = 2 * np.pi


def _mode(f_hz: float, zeta: float):
    w = TWO_PI * f_hz
    return ([w * w], [1.0, 2 * zeta * w, w * w])


# The plants: sections, modes (Hz, zeta) for the grid and the notches, the loop and the specs.
PLANTS = {
    # a voice-coil actuator: 12 g moving mass, 2.5 N/A, current in, position out, and three
    # flexible modes (a 1/(m s^2) double integrator; issue 29's kind of plant)
    "voice_coil": {
        "sections": [([2.5 / 0.012], [1.0, 0.0, 0.0]), _mode(3400, 0.02), _mode(5600, 0.015),
                     _mode(7900, 0.03)],
        "modes": [(3400, 0.02), (5600, 0.015), (7900, 0.03)],
        "fs": 50e3, "gm": 1.5, "pm": 50.0, "fc": 500.0, "W": 5e4,
    },
}
# the same voice coil at a 50 Hz crossover, where a plain PID keeps the modes below 1/g
PLANTS["voice_coil_50"] = dict(PLANTS["voice_coil"], fc=50.0)


def _grid(p: dict, notch_hz=()) -> np.ndarray:
    fs, fc = p["fs"], p["fc"]
    parts = [np.geomspace(fc / 500, 0.999 * fs / 2, 4000)]
    for f, z in list(p["modes"]) + [(f, 0.05) for f in notch_hz]:
        parts.append(f * (1 + np.linspace(-1, 1, 500) ** 3 * max(40 * z, 0.05)))
    w = TWO_PI * np.unique(np.concatenate(parts))
    return w[(w > 0) & (w < np.pi * fs)]


def _tustin_s(w: np.ndarray, fs: float, prewarp_hz: float) -> np.ndarray:
    w1 = TWO_PI * prewarp_hz
    return 1j * w1 / np.tan(w1 / (2 * fs)) * np.tan(w / (2 * fs))


def _notch_response(s: np.ndarray, notches) -> np.ndarray:
    f = np.ones(s.shape, complex)
    for fn, zz, zp in notches:
        wn = TWO_PI * fn
        f *= (s * s + 2 * zz * wn * s + wn * wn) / (s * s + 2 * zp * wn * s + wn * wn)
    return f


class Loop:
    """The sampled loop of one plant, linear in (kp, ki, kd)."""

    def __init__(self, p: dict, notches=()):
        self.p, self.notches = p, tuple(notches)
        self.fs = p["fs"]
        self.pd = exact_zoh(sections_ss(p["sections"]), 0.0, self.fs)
        self.w = _grid(p, [n[0] for n in self.notches])
        self.basis = self.basis_at(self.w)
        self.w_nyq = np.array([np.pi * self.fs * (1 - 1e-9)])
        self.origin = 1 + sum(int(np.sum(np.asarray(den, float) == 0.0))
                              for _, den in p["sections"])  # the PID's and the plant's
        self.basis_nyq = self.basis_at(self.w_nyq)

    def basis_at(self, w: np.ndarray) -> np.ndarray:
        s = _tustin_s(w, self.fs, self.p["fc"])
        W = self.p["W"]
        f = _notch_response(s, self.notches) * frequency_values(self.pd, w)
        return np.stack([f, f / s, f * W * s / (s + W)], axis=1)

    def approx_ok(self, gains: np.ndarray) -> np.ndarray:
        """Candidates (rows kp, ki, kd) that pass the specs on the grid, with slack."""
        p = self.p
        L = gains @ self.basis.T
        lm = np.log(np.abs(L))
        ok = np.ones(gains.shape[0], bool)
        above = lm > 0
        first_below = np.argmax(~above, axis=1)
        wc_low = self.w[first_below]
        ok &= above[:, 0] & (wc_low >= 0.98 * TWO_PI * p["fc"])
        ok &= ~above[:, -1]
        ph = np.angle(-L)
        cross = np.diff(np.sign(lm), axis=1) != 0
        ok &= ~np.any(cross & (np.abs(ph[:, :-1]) < np.radians(p["pm"] - 2.0))
                      & (np.abs(ph[:, 1:]) < np.radians(p["pm"] - 2.0)), axis=1)
        im = np.sign(L.imag)
        pc = (np.diff(im, axis=1) != 0) & (L.real[:, :-1] < 0)
        weak = np.abs(lm[:, :-1]) < np.log(p["gm"]) - 0.05
        ok &= ~np.any(pc & weak, axis=1)
        ln = (gains @ self.basis_nyq.T)[:, 0]
        ok &= ~((ln.real < 0) & (np.abs(np.log(np.abs(ln))) < np.log(p["gm"]) - 0.05))
        # Nyquist count over z = e^{jwT}, 0 < w <= pi/T (the plant's and the PID's
        # integrators at z = 1 indented): no closed-loop pole outside the unit circle
        g = 1 + np.concatenate([L, ln[:, None]], axis=1)
        turn = np.sum(np.angle(g[:, 1:] / g[:, :-1]), axis=1)
        ok &= np.abs(-(2 * turn - self.origin * np.pi) / (2 * np.pi)) < 0.25
        return ok

    def exact(self, g: np.ndarray) -> dict:
        """The exact check of one candidate (module doc, step 3)."""
        kp, ki, kd = (float(x) for x in g)

        def fn(w):
            return self.basis_at(np.asarray(w, float)) @ g

        modes = [f for f, _ in self.p["modes"]] + [n[0] for n in self.notches]
        m = refined_margins(fn, self.fs, self.p["fc"] / 500, modes, n=20_000)
        k = tustin_controller(pid_sections(kp, ki, kd, self.p["W"], self.notches), self.fs,
                              self.p["fc"])
        m["radius"] = spectral_radius(closed_loop_matrix(self.pd, k, 0))
        p = self.p
        m["meets"] = bool(m["radius"] < 1 and m["phase_margin_deg"] >= p["pm"]
                          and abs(np.log(m["gain_margin"])) >= np.log(p["gm"])
                          and m["crossover_hz"] >= p["fc"])
        return m


def search(p: dict, notches=(), *, exact_top: int = 40) -> dict:
    """The search of the module doc on one plant and structure."""
    t0 = time.perf_counter()
    loop = Loop(p, notches)
    wc = np.array([TWO_PI * p["fc"]])
    b = np.abs(loop.basis_at(wc)[0])  # |phi_i P| at the crossover: the gains' natural scale
    dec = np.geomspace(1e-3, 1e3, 25)
    kps = np.concatenate([-dec, [0.0], dec]) / b[0]
    kds = np.concatenate([-dec, [0.0], dec]) / b[2]
    kis = np.geomspace(1e-3, 1e3, 25) / b[1]
    grid = np.array(np.meshgrid(kps, kis, kds, indexing="ij")).reshape(3, -1).T
    survivors = []
    for i in range(0, grid.shape[0], 2000):
        g = grid[i:i + 2000]
        survivors.append(g[loop.approx_ok(g)])
    surv = np.concatenate(survivors)
    result: dict = {"candidates": int(grid.shape[0]), "approx_survivors": int(surv.shape[0]),
                    "best": None, "exact_checked": 0}
    if surv.size:
        # a finer grid around the best survivors
        best = surv[np.argsort(-surv[:, 1])[:5]]
        fine = np.geomspace(10 ** -0.125, 10 ** 0.125, 5)
        extra = np.concatenate([np.array(np.meshgrid(fine * a, fine * b_, fine * c,
                                                     indexing="ij")).reshape(3, -1).T
                                for a, b_, c in best])
        surv = np.concatenate([surv, extra[loop.approx_ok(extra)]])
        order = np.argsort(-surv[:, 1])[:exact_top]
        for g in surv[order]:
            result["exact_checked"] += 1
            m = loop.exact(g)
            if m["meets"]:
                result["best"] = {"kp": float(g[0]), "ki": float(g[1]), "kd": float(g[2]),
                                  "gain_margin": m["gain_margin"],
                                  "phase_margin_deg": m["phase_margin_deg"],
                                  "crossover_hz": m["crossover_hz"], "radius": m["radius"]}
                break
    result["seconds"] = round(time.perf_counter() - t0, 1)
    return result


def run() -> dict:
    out = {}
    for name, p in PLANTS.items():
        notches = [(f, z, 0.5) for f, z in p["modes"] if f > p["fc"]]
        out[name] = {"plant": {k: v for k, v in p.items() if k != "sections"},
                     "pid": search(p), "pid_notches": search(p, notches),
                     "notches": notches}
        print(name, json.dumps(out[name], indent=1))
    return out


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--plant", help="one plant of PLANTS")
    ap.add_argument("--fc", type=float, help="another crossover spec, Hz")
    ap.add_argument("--notches", action="store_true", help="with notches at the modes")
    args = ap.parse_args()
    if args.plant:
        q = dict(PLANTS[args.plant], **({"fc": args.fc} if args.fc else {}))
        nn = [(f, z, 0.5) for f, z in q["modes"] if f > q["fc"]] if args.notches else []
        print(json.dumps(search(q, nn), indent=1))
        sys.exit(0)
    res = run()
    if args.write:
        (HERE / "sampled_pid_search.json").write_text(json.dumps(res, indent=1) + "\n")
