"""Discrete realisation of a controller's blocks for deployment."""

from __future__ import annotations

from typing import Literal, cast

from ..artefacts import DiscreteBlock, DiscreteController
from ..lti import Tf, discretize, sos

__all__ = ["discretize_blocks"]


def discretize_blocks(blocks: dict[str, Tf], sample_rate_hz: float, method: str = "tustin",
                      prewarp_hz: float | None = None) -> DiscreteController:
    """Discretise every named block at one sample rate (:func:`fts_tool.lti.discretize`).

    Parameters
    ----------
    blocks : dict of str to Tf
        The continuous, delay-free blocks by name (``feedback`` must be one of them; e.g.
        ``dob_q``, ``dob_q_inverse_plant``, ``feedforward``).
    sample_rate_hz : float
        The controller's sample rate, Hz.
    method : {"tustin", "zoh"}
        The map from s to z, the same for every block.
    prewarp_hz : float, optional
        Tustin only: the pre-warp frequency, Hz (recorded as None for ``zoh``).

    Returns
    -------
    DiscreteController
        Every block's z-domain coefficients (descending powers of z) and second-order
        sections [b0, b1, b2, 1, a1, a2], with the rate, method and pre-warp frequency.

    Raises
    ------
    InputError
        As :func:`fts_tool.lti.discretize` (an invalid method, sample rate or pre-warp
        frequency, an improper block).
    """
    out = {}
    for name, tf in blocks.items():
        d = discretize(tf, sample_rate_hz, method, prewarp_hz)
        out[name] = DiscreteBlock(num=d.num.tolist(), den=d.den.tolist(), sos=sos(d))
    return DiscreteController(sample_rate_hz=sample_rate_hz,
                              method=cast(Literal["tustin", "zoh"], method),
                              prewarp_hz=prewarp_hz if method == "tustin" else None,
                              blocks=out)
