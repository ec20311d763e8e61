"""fts.report/3 (issue 15): the upgrade of version 2, the schema's contract."""

from __future__ import annotations

import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.errors import InputError

V2 = {"schema": "fts.report/2", "passed": False,
      "checks": [{"name": "phase_margin_deg", "value": 40.0, "limit": 50.0, "unit": "deg",
                  "passed": False}],
      "metrics": {"loop": {"gain_margin": 2.0, "phase_margin_deg": 40.0,
                           "crossings": {"gain_crossovers_hz": [500.0],
                                         "phase_margins_deg": [40.0],
                                         "phase_crossovers_hz": [1300.0],
                                         "gain_margins": [2.0]},
                           "closed_loop_stable": True},
                  "closed_loop": {"pid": {"bandwidth_hz": 900.0}},
                  "full_configuration": "pid",
                  "tracking": {"pid": {"sine": {"max_abs_error_m": 1e-6,
                                                "rms_error_m": 7e-7}}}},
      "settings": {"strategy": "pid", "requirements_source": "controller specs",
                   "sample_rate_hz": 5e4, "computation_delay": True, "delay_samples": 0}}


def test_report_v2_is_upgraded_to_one_plant():
    r = parse_artefact(V2, "report")
    assert r.schema_ == "fts.report/4"
    assert len(r.plants) == 1 and r.plants[0].passed is False
    # version 2 checked the continuous loop and applied its delay flag as one sample
    assert r.metrics.loop.loop == "continuous" and r.settings.loop == "continuous"
    assert r.settings.computation_delay_samples == 1
    assert r.metrics.tracking["pid"]["sine"].max_abs_error_m == 1e-6
    assert r.checks[0].kind == "requirement" and r.checks[0].plant is None
    assert [c.name for c in r.failed()] == ["phase_margin_deg"]


def test_report_v3_needs_a_plant():
    data = {**{k: v for k, v in V2.items() if k != "metrics"}, "schema": "fts.report/3",
            "plants": [], "settings": {"strategy": "pid", "requirements_source": "none"}}
    with pytest.raises(InputError, match="plants"):
        parse_artefact(data, "report")
