"""Open-loop stability of every exported discrete block (issue 15: blocks safe to deploy).

A block runs on the target as a difference equation; one with a pole outside the unit circle
grows without bound unless a loop around it keeps it in check (the IFF paper's equivalent
controller, Eq. 18, with beta < 0, is such a block). Integrators (poles at z = 1) are expected
in a feedback controller and are named as such.
"""

from __future__ import annotations

import numpy as np

from ..artefacts.report import BlockStability
from ..lti import DTf

__all__ = ["block_stability"]

_ROLES = {"feedback": "runs inside the feedback loop",
          "dob_q": "runs inside the DOB loop",
          "dob_q_inverse_plant": "runs inside the DOB loop",
          "feedforward": "runs open loop on the reference",
          "iff": "runs inside the IFF damping loop"}


def _one(name: str, block: DTf) -> tuple[BlockStability, str | None]:
    poles = block.poles()
    if poles.size == 0:
        return BlockStability(name=name, stable=True, note="static gain"), None
    mags = np.abs(poles)
    top = float(np.max(mags))
    on_circle = np.abs(poles - 1.0) < 1e-9
    outside = mags > 1.0 + 1e-12
    stable = bool(np.all(mags < 1.0 - 1e-12))
    role = _ROLES.get(name, "")
    if np.any(outside):
        worst = poles[int(np.argmax(mags))]
        note = f"open-loop unstable (pole at z = {worst:.4g}); {role}".rstrip("; ")
        warning = (f"the exported block '{name}' is open-loop unstable (pole at z = "
                   f"{worst:.4g}, |z| = {top:.4g}): it diverges unless the loop around it is "
                   f"closed ({role or 'no loop holds it'})")
        return BlockStability(name=name, stable=False, max_pole_magnitude=top,
                              note=note), warning
    if np.any(on_circle):
        n = int(np.sum(on_circle))
        note = f"{n} integrator{'s' if n > 1 else ''} (z = 1); {role}".rstrip("; ")
        return BlockStability(name=name, stable=stable, max_pole_magnitude=top,
                              note=note), None
    return BlockStability(name=name, stable=stable, max_pole_magnitude=top,
                          note=None if stable else "pole on the unit circle"), None


def block_stability(blocks: dict[str, DTf]) -> tuple[list[BlockStability], list[str]]:
    """One record per block, and a warning for each open-loop unstable one.

    Parameters
    ----------
    blocks : dict of str to DTf
        The discrete blocks that run, by name (``"feedback"``, ``"dob_q"``,
        ``"dob_q_inverse_plant"``, ``"feedforward"``, ``"iff"``: the keys of
        :attr:`fts_tool.verify.sampling.LoopSettings.blocks`); the name selects which loop the
        note says holds the block.

    Returns
    -------
    records : list of BlockStability
        One per block, in the order of ``blocks``: ``stable`` (every pole strictly inside the
        unit circle, margin 1e-12), the largest pole magnitude (absent for a static gain) and a
        note (static gain, integrators at z = 1, open-loop unstable, or a pole on the unit
        circle).
    warnings : list of str
        One message per block with a pole outside the unit circle (|z| > 1 + 1e-12), naming the
        worst pole and the loop that must hold the block; integrators give no warning.
    """
    records, warnings = [], []
    for name, block in blocks.items():
        rec, warning = _one(name, block)
        records.append(rec)
        if warning:
            warnings.append(warning)
    return records, warnings
