"""Independent re-check of a repetitive controller's stability condition (issue 26).

numpy and python-control only: no fts_tool code. It reads the plain JSON of a plant and of a
controller (``fts.controller/4`` with its ``repetitive`` record) and evaluates, on its own
dense grid up to the Nyquist frequency,

    c(w) = |Q(e^{jwT}) H(e^{jwT})| |1 - k L(e^{jwT}) T(e^{jwT})|,

with the record's taps read by the conventions the record states:
Q = sum_i q_i z^(m - i) (2m + 1 taps), H = z^-N for an integer N, else
z^-(N_i - 1) sum_i h_i z^-i (4 taps), L = sum_i l_i z^(p - i), p = learning_lead_samples.

T is the designed loop from reference to output, rebuilt here:

- on a model: the continuous plant behind a zero-order hold, as python-control's ZOH
  discretisation of the *lifted* plant (fine step T/q, the delay after the hold as whole fine
  steps, the input held for q fine steps; exact when the delay is a whole number of fine
  steps, else rounded to the nearest one and the rounding is returned);
- on a measured FRF: its values times the hold's response (1 - e^{-jwT})/(jwT) after the
  hold delay the model carried is removed (aliasing ignored, as for any FRF);
- with the controller's discrete blocks as python-control transfer functions and m samples
  of computation delay: T = (C + F) P / (1 - Q_d + P (C + Q_d/P_m)) with the DOB, else
  (C + F) P / (1 + C P) (FTS paper Fig. 3).

Run as a script: ``python tests/reference/repetitive_check.py plant.json controller.json``
prints the worst value on the model and on the FRF.
"""

from __future__ import annotations

import json
import sys

import control
import numpy as np


def _blocks(controller: dict) -> tuple[float, dict[str, control.TransferFunction]]:
    d = controller["discrete"]
    dt = 1.0 / d["sample_rate_hz"]
    return dt, {k: control.tf(b["num"], b["den"], dt) for k, b in d["blocks"].items()}


def _response(sys_: control.LTI, w: np.ndarray) -> np.ndarray:
    return np.asarray(control.frequency_response(sys_, w).complex).ravel()


def _fts3(params: dict) -> tuple[list[float], list[float]]:
    """The FTS paper's Eq. 8: gain w0^2 / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2))."""
    w0 = 2 * np.pi * params["f0_hz"]
    den = np.polymul([params["tau_s"], 1.0], [1.0, 2 * params["zeta"] * w0, w0**2])
    return [params["gain"] * w0**2], list(den)


def model_of(plant: dict) -> tuple[list[float], list[float], float]:
    """(num, den, delay) of the plant's model: fts3 parameters or rational coefficients."""
    m = plant["model"]
    if m.get("structure") == "fts3" or "params" in m:
        num, den = _fts3(m["params"])
    else:
        num, den = m["num"], m["den"]
    return num, den, float(m.get("delay_s", 0.0))


def lifted_zoh(num, den, delay_s: float, dt: float, q: int) -> tuple[control.StateSpace, float]:
    """The plant num/den e^{-s delay} behind a ZOH of period dt, at the slow rate; the delay
    is rounded to whole fine steps dt/q (the rounding, s, is returned)."""
    fine = dt / q
    d = int(round(delay_s / fine))
    sys_ = control.c2d(control.ss(control.tf(num, den)), fine, "zoh")
    if d:
        sys_ = sys_ * control.ss(control.tf([1.0], [1.0] + [0.0] * d, fine))
    a, b, c, dd = (np.asarray(x) for x in control.ssdata(sys_))
    a_slow = np.linalg.matrix_power(a, q)
    b_slow = sum(np.linalg.matrix_power(a, i) @ b for i in range(q))
    return control.ss(a_slow, b_slow, c, dd, dt), d * fine - delay_s


def closed_loop(blocks: dict[str, control.TransferFunction], p: np.ndarray, w: np.ndarray
                ) -> np.ndarray:
    """T = r -> y on w from the blocks and the plant's response p (delays included)."""
    c = _response(blocks["feedback"], w)
    f = _response(blocks["feedforward"], w) if "feedforward" in blocks else 0.0
    if "dob_q" in blocks:
        qd = _response(blocks["dob_q"], w)
        qi = _response(blocks["dob_q_inverse_plant"], w)
        return (c + f) * p / (1 - qd + p * (c + qi))
    return (c + f) * p / (1 + c * p)


def _loop_settings(controller: dict) -> tuple[int, float]:
    design = controller.get("design") or {}
    return int(design.get("computation_delay_samples", 0)), float(design.get("hold_delay_s", 0))


def fine_steps(delay_s: float, dt: float, most: int = 200) -> int:
    """The fewest fine steps per sample (at most ``most``) on which the delay is whole."""
    for q in range(1, most + 1):
        x = delay_s / (dt / q)
        if abs(x - round(x)) < 1e-6:
            return q
    return most


def model_closed_loop(plant: dict, controller: dict, w: np.ndarray
                      ) -> tuple[np.ndarray, float]:
    """T on w from the plant's model (and the delay rounding, s)."""
    dt, blocks = _blocks(controller)
    m, hold = _loop_settings(controller)
    num, den, delay = model_of(plant)
    rest = max(delay - hold, 0.0)
    pd, rounding = lifted_zoh(num, den, rest, dt, fine_steps(rest, dt))
    p = _response(control.tf(pd), w) * np.exp(-1j * w * dt * m)
    return closed_loop(blocks, p, w), rounding


def frf_closed_loop(plant: dict, controller: dict) -> tuple[np.ndarray, np.ndarray]:
    """(w, T) on the FRF's lines below the Nyquist frequency."""
    dt, blocks = _blocks(controller)
    m, hold = _loop_settings(controller)
    f = np.asarray(plant["frf"]["freq_hz"], float)
    h = np.asarray(plant["frf"]["re"]) + 1j * np.asarray(plant["frf"]["im"])
    keep = (f > 0) & (f < 0.999 / (2 * dt))
    w = 2 * np.pi * f[keep]
    hold_response = (1 - np.exp(-1j * w * dt)) / (1j * w * dt)
    p = h[keep] * np.exp(1j * w * hold) * hold_response * np.exp(-1j * w * dt * m)
    return w, closed_loop(blocks, p, w)


def _dtft(taps, first_power: int, w: np.ndarray, dt: float) -> np.ndarray:
    """sum_i taps[i] z^-(first_power + i) at z = e^{j w dt}."""
    k = first_power + np.arange(len(taps))
    return np.exp(-1j * np.outer(w * dt, k)) @ np.asarray(taps, float)


def condition(controller: dict, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """|Q H| |1 - k L T| on w (the module docstring's conventions)."""
    rc = controller["repetitive"]
    dt = 1.0 / controller["discrete"]["sample_rate_hz"]
    q = rc["q_taps"]
    m = (len(q) - 1) // 2
    qw = _dtft(q, -m, w, dt)
    n = rc["period_samples"]
    h = rc["interpolation_taps"]
    if len(h) == 1:
        hw = np.ones_like(w, dtype=complex)
    else:
        whole = int(np.floor(n + 1e-9))
        hw = _dtft(h, whole - 1, w, dt) * np.exp(1j * w * dt * n)  # relative to z^-N
    lw = _dtft(rc["learning_taps"], -rc["learning_lead_samples"], w, dt)
    return np.abs(qw * hw) * np.abs(1 - rc["learning_gain"] * lw * t)


def dense_grid(fs: float, resonances_hz=(), n: int = 20_000) -> np.ndarray:
    """rad/s: n linear points to just below the Nyquist frequency, a log grid from 1 Hz, and
    2000 points within +/- 5 % of each resonance."""
    f = [np.linspace(fs / 2 / n, 0.99999 * fs / 2, n), np.geomspace(1.0, 0.99999 * fs / 2, 4000)]
    f += [np.linspace(0.95 * r, 1.05 * r, 2000) for r in resonances_hz if r < fs / 2]
    return 2 * np.pi * np.unique(np.concatenate(f))


def worst(plant: dict, controller: dict, resonances_hz=()) -> dict[str, tuple[float, float]]:
    """data -> (max condition, where in Hz): on the model (dense grid) and the FRF (lines)."""
    fs = controller["discrete"]["sample_rate_hz"]
    out = {}
    if plant.get("model"):
        w = dense_grid(fs, resonances_hz)
        t, _ = model_closed_loop(plant, controller, w)
        c = condition(controller, w, t)
        out["model"] = (float(c.max()), float(w[np.argmax(c)] / (2 * np.pi)))
    if plant.get("frf"):
        w, t = frf_closed_loop(plant, controller)
        c = condition(controller, w, t)
        out["frf"] = (float(c.max()), float(w[np.argmax(c)] / (2 * np.pi)))
    return out


if __name__ == "__main__":
    plant_file, controller_file = sys.argv[1:3]
    with open(plant_file) as fh:
        pl = json.load(fh)
    with open(controller_file) as fh:
        co = json.load(fh)
    res = [p["params"]["f0_hz"] for p in [pl.get("model") or {}] if "params" in p]
    for data, (value, at) in worst(pl, co, res).items():
        print(f"{data}: max |Q H (1 - k L T)| = {value:.4f} at {at:.5g} Hz")
