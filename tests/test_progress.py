"""The library's progress callbacks (``progress(stage, done, total)``, issue 18): every long
step reports counts that never go back and reach the stage's total; the CLI's renderer draws
nothing with -q, --json or without a terminal."""

from __future__ import annotations

import io
import sys
from collections import defaultdict

import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.cli.common import progress_bar
from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.measure import simulate_measurement
from fts_tool.io import TimeSeries
from fts_tool.mechanism.optimize import OptimizeConfig, pareto_designs, tolerance_study
from fts_tool.mechanism.run import optimize
from fts_tool.sim import chirp
from fts_tool.systems import plant_model

from .conftest import FTS_PLANT


class Recorder:
    """Calls by stage (the name before a colon)."""

    def __init__(self) -> None:
        self.calls: dict[str, list[tuple[int, int]]] = defaultdict(list)

    def __call__(self, stage: str, done: int, total: int) -> None:
        self.calls[stage.split(":", 1)[0]].append((done, total))

    def assert_complete(self, *stages: str) -> None:
        assert set(stages) <= set(self.calls), sorted(self.calls)
        for stage, calls in self.calls.items():
            done = [d for d, _ in calls]
            totals = {t for _, t in calls}
            assert len(totals) == 1, (stage, totals)
            assert done == sorted(done), (stage, done)
            assert done[-1] == totals.pop(), (stage, calls[-3:])


def test_tolerance_study_reports_every_sample():
    cfg = OptimizeConfig()
    rec = Recorder()
    tol = tolerance_study(cfg, cfg.design, 1e-5, samples=250, progress=rec)
    rec.assert_complete("tolerance Monte-Carlo")
    assert rec.calls["tolerance Monte-Carlo"][-1] == (250, 250)
    assert len(rec.calls["tolerance Monte-Carlo"]) == 3  # three batches of at most 100
    # the batches give the same study as one vectorised evaluation
    assert tol.samples == 250
    assert tol.f1_hz == tolerance_study(cfg, cfg.design, 1e-5, samples=250).f1_hz


def test_pareto_reports_both_stages_and_rounds_to_a_power_of_two():
    rec = Recorder()
    designs = pareto_designs(OptimizeConfig(), 3, samples=1000, progress=rec)
    rec.assert_complete("Pareto candidates", "Pareto filter")
    assert rec.calls["Pareto candidates"][-1] == (1024, 1024)  # 1000 -> 2**10 Sobol points
    assert 1 <= len(designs) <= 3


def test_optimize_reports_generations_up_to_maxiter():
    rec = Recorder()
    optimize(maxiter=3, popsize=4, progress=rec)
    rec.assert_complete("differential evolution")
    assert rec.calls["differential evolution"][-1] == (3, 3)


def test_identify_reports_its_stages():
    fs = 50e3
    _, u = chirp(10, 5000, 0.2, fs, 1.0)
    y, _ = simulate_measurement(plant_model(parse_artefact(FTS_PLANT, "plant")), u, fs,
                                noise=0.005, noise_relative=True, seed=0)
    rec = Recorder()
    identify(TimeSeries(fs, u, y), IdentifyOptions(fmin=10, fmax=5000, progress=rec))
    rec.assert_complete("FRF estimate", "model fit", "order scan (noise weighting)",
                        "nonlinearity check")


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("quiet, json_out, tty, drawn", [
    (False, False, True, True), (True, False, True, False), (False, True, True, False),
    (False, False, False, False)])
def test_renderer_only_on_a_terminal_without_quiet(monkeypatch, quiet, json_out, tty, drawn):
    import fts_tool.cli.common as common

    stream = _Tty() if tty else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(common, "_console", None)  # a console on this stream
    with progress_bar(quiet, json_out) as bar:
        assert (bar is not None) == drawn
        if bar is not None:
            bar("stage", 1, 2)
            bar("stage: status", 2, 2)
    if not drawn:
        assert stream.getvalue() == ""


def test_chunks_cover_the_range_in_pieces_of_at_most_size():
    from fts_tool.progress import chunks

    assert list(chunks(5, 2)) == [slice(0, 2), slice(2, 4), slice(4, 5)]
    assert list(chunks(0, 3)) == []


@pytest.mark.parametrize("size", [0, -1])
def test_chunks_refuse_a_size_below_one(size):
    """size 0 gave n empty slices, a negative one slices such as slice(0, -1)."""
    from fts_tool.errors import InputError
    from fts_tool.progress import chunks

    with pytest.raises(InputError, match=rf"size.*at least 1.*{size}"):
        list(chunks(5, size))
