"""Regression tests of reviewed defects in fts_tool.plots (verify's figures and reports)."""

from __future__ import annotations

import dataclasses
import functools

from fts_tool.artefacts import parse_artefact
from fts_tool.plots.verify import _nyquist

TAU = 0.01  # s
GAIN = 2.0  # K/W
AMP = 0.5  # K
F_HZ = 10.0


@functools.cache
def _thermal():
    """A heater (W) warming a part (K): P = 2/(0.01 s + 1) K/W under C = 1 at 40 kHz."""
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.requirements import Requirements
    from fts_tool.verify.run import check

    plant = parse_artefact({"schema": "fts.plant/1", "units": {"input": "W", "output": "K"},
                            "model": {"num": [GAIN], "den": [TAU, 1.0]}}, "plant")
    block = {"num": [1.0], "den": [1.0], "sos": [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    c = parse_artefact({"schema": "fts.controller/3", "feedback": {"num": [1.0], "den": [1.0]},
                        "discrete": {"sample_rate_hz": 40e3, "method": "tustin",
                                     "blocks": {"feedback": block}}}, "controller")
    return check(plant, c, Requirements(), VerifyOptions(
        scenarios=("sine",), frequency_hz=F_HZ, amplitude=AMP, hysteresis=0.0,
        saturation=0.0, duration_s=0.5))


# --- Nyquist with a loop through -1 -----------------------------------------------------------

def test_nyquist_with_a_zero_stability_margin():
    pr = _thermal().plants[0]
    pr = dataclasses.replace(pr, margins=dataclasses.replace(pr.margins, stability_margin=0.0))
    fig = _nyquist(pr)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "|1+L| = 0.00 (Ms = inf)" in labels
