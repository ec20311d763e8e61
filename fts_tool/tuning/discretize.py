"""Discretisation of controller blocks for deployment (Tustin with pre-warping, or ZOH)."""

from __future__ import annotations

import numpy as np

from ..artefacts.models import DiscreteBlock, DiscreteController
from ..errors import InputError
from ..systems import Tf

__all__ = ["discretize", "discretize_blocks", "METHODS"]

METHODS = ("tustin", "zoh")


def discretize(tf: Tf, sample_rate_hz: float, method: str = "tustin",
               prewarp_hz: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """z-domain (num, den), descending powers of z, den[0] = 1.

    Tustin pre-warps at ``prewarp_hz`` so that the discrete block matches the continuous one
    exactly there (the crossover, by default): MATLAB ``c2d(..., 'tustin', PrewarpFrequency)``.
    """
    import control

    if method not in METHODS:
        raise InputError(f"unknown discretisation {method!r}; expected one of: "
                         f"{', '.join(METHODS)}", where="--discretization")
    sysc = control.tf(np.asarray(tf[0], float), np.asarray(tf[1], float))
    kwargs = {}
    if method == "tustin" and prewarp_hz:
        kwargs["prewarp_frequency"] = 2 * np.pi * prewarp_hz
    sysd = control.sample_system(sysc, 1.0 / sample_rate_hz, method=method, **kwargs)
    num = np.atleast_1d(np.squeeze(sysd.num[0][0])).astype(float)
    den = np.atleast_1d(np.squeeze(sysd.den[0][0])).astype(float)
    num, den = num / den[0], den / den[0]
    return num, den


def _sos(num: np.ndarray, den: np.ndarray) -> list[list[float]]:
    from scipy.signal import tf2sos

    n = max(num.size, den.size)
    num = np.pad(num, (n - num.size, 0))
    den = np.pad(den, (n - den.size, 0))
    return tf2sos(num, den).tolist()


def discretize_blocks(blocks: dict[str, Tf], sample_rate_hz: float, method: str = "tustin",
                      prewarp_hz: float | None = None) -> DiscreteController:
    """Discretise every named block at one sample rate."""
    out = {}
    for name, tf in blocks.items():
        num, den = discretize(tf, sample_rate_hz, method, prewarp_hz)
        out[name] = DiscreteBlock(num=num.tolist(), den=den.tolist(), sos=_sos(num, den))
    return DiscreteController(sample_rate_hz=sample_rate_hz, method=method,  # type: ignore[arg-type]
                              prewarp_hz=prewarp_hz if method == "tustin" else None,
                              blocks=out)
