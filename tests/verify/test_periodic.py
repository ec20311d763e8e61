"""The periodic scenario and the repetitive controller in the loop (issue 26).

Expected values: closed forms for the surfaces (a tilt has no rotational mean, a polar map
returns its nodes), numpy recomputations from the simulated traces for every reported figure
(per-revolution errors, steady state, form-error PV/RMS, the map's bins), and for the
acceptance runs the issue's own criterion against the same loop without the repetitive
controller.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import dumps_artefact, parse_artefact
from fts_tool.errors import InputError
from fts_tool.sim import PolarMap, Surface, SurfaceTerm, tool_path
from fts_tool.tuning.pid import tune_pid
from fts_tool.tuning.repetitive import design_repetitive
from fts_tool.verify import check
from fts_tool.verify.common import VerifyOptions
from fts_tool.verify.requirements import load_requirements
from fts_tool.verify.surface import load_surface, surface_from_dict

from ..conftest import EXAMPLES, FTS_PLANT, one_line_error, run_fts, write_json
from ..reference import repetitive_check as ref

FS = 50e3
MICROGRID = EXAMPLES / "fts_zhu2019" / "microgrid.toml"


@pytest.fixture(scope="module")
def quick():
    """Eq. 19 with a quick design (the LP, no DOB or feedforward) and a repetitive
    controller at 250 Hz (N = 200 samples)."""
    plant = parse_artefact(FTS_PLANT, "plant")
    c = tune_pid(plant, method="lp", dob_cutoff_hz=None, ff_cutoff_hz=None).artefact
    return plant, design_repetitive(c, plant, repetitive_hz=250.0).artefact


def test_surface_terms_closed_forms():
    """A tilt's rotational mean is 0, so its FTS command is the tilt itself; an off-axis
    sphere's is its sag minus the sag's mean around the circle (integrated here); a polar
    map gives its nodes and is periodic in angle."""
    t = np.arange(2000) / FS
    tilt = Surface(1e-3, (SurfaceTerm("tilt", slope_x=2e-4, slope_y=-1e-4),))
    r, rho, theta = tool_path(tilt, t, 50.0, 2e-6)
    np.testing.assert_allclose(rho, 1e-3 - 2e-6 * 50.0 * t)
    np.testing.assert_allclose(r, 2e-4 * rho * np.cos(theta) - 1e-4 * rho * np.sin(theta),
                               rtol=0, atol=1e-15)
    sph = Surface(1e-3, (SurfaceTerm("sphere", radius_m=0.02, center_x_m=3e-4),))
    r, rho, theta = tool_path(sph, t, 50.0, 2e-6)
    ring = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    for i in (0, 777, 1999):
        x, y = rho[i] * np.cos(theta[i]), rho[i] * np.sin(theta[i])
        sag = 0.02 - np.sqrt(0.02**2 - (x - 3e-4) ** 2 - y**2)
        xs, ys = rho[i] * np.cos(ring), rho[i] * np.sin(ring)
        mean = np.mean(0.02 - np.sqrt(0.02**2 - (xs - 3e-4) ** 2 - ys**2))
        # the mean is interpolated between 4 radii per revolution: feed^2/(128 R) = 1.6e-12
        assert r[i] == pytest.approx(sag - mean, abs=2e-12)
    z = np.array([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0]])
    pm = PolarMap(np.array([0.0, 1e-3]), np.array([0.0, 1.0, 2.0, 3.0]), z)
    assert pm.height(np.array([1e-3]), np.array([2.0]))[0] == pytest.approx(6.0)
    assert pm.height(np.array([0.5e-3]), np.array([1.5]))[0] == pytest.approx(3.5)
    wrap = 3.0 + (2 * np.pi - 3.0) / 2  # halfway from the last angle back to the first
    assert pm.height(np.array([0.0]), np.array([wrap]))[0] == pytest.approx(1.5)


def test_surface_file_reads_and_refuses():
    s = load_surface(MICROGRID)
    assert s.name == "micro-grid" and s.aperture_radius_m == 1e-3
    assert s.terms[0] == SurfaceTerm("grid", amplitude_m=1.25e-6, period_x_m=250e-6,
                                     period_y_m=250e-6)
    bad = [({"surface": {"aperture_radius_m": 1e-3, "terms": [{"kind": "zernike"}]}},
            "unknown kind 'zernike'"),
           ({"surface": {"aperture_radius_m": 1e-3, "terms": [{"kind": "grid",
                                                              "amplitude_m": 1e-6}]}},
            "needs period_x_m"),
           ({"surface": {"aperture_radius_m": 1e-3, "terms": [{"kind": "tilt",
                                                              "slope": 1}]}}, "slope_x"),
           ({"surface": {"aperture_radius_m": -1.0, "terms": []}}, "positive aperture"),
           ({"surface": {"aperture_radius_m": 1e-3}}, "expected [[surface.terms]]"),
           ({"surface": {"aperture_radius_m": 1e-3, "polar": {
               "radius_m": [0, 1e-3], "angle_rad": [0, 1], "height_m": [[0, 0]]}}}, "2 rows"),
           ({"surfaces": {}}, "unknown table")]
    for data, needle in bad:
        with pytest.raises(InputError, match=needle.replace("[", r"\[")):
            surface_from_dict(data)


def _per_revolution(e: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    rows = e[: (e.size // n) * n].reshape(-1, n)
    return np.max(np.abs(rows), axis=1), np.sqrt(np.mean(rows**2, axis=1))


def test_periodic_figures_are_those_of_the_trace(quick):
    """Every figure of the periodic record, recomputed here from the simulated error."""
    plant, c = quick
    res = check(plant, c, options=VerifyOptions(scenarios=("periodic",), revolutions=12,
                                                noise_rms=1e-9))
    m = res.artefact.metrics.periodic
    assert list(m) == ["pid", "pid+rc"]
    base, rc = res.plants[0].periodic["pid"], res.plants[0].periodic["pid+rc"]
    for name, tr in (("pid", base), ("pid+rc", rc)):
        e = tr.result.error[0]
        assert e.size == 12 * 200
        mx, rms = _per_revolution(e, 200)
        np.testing.assert_allclose(m[name].per_revolution_max_abs_error_m, mx, rtol=1e-12)
        np.testing.assert_allclose(m[name].per_revolution_rms_error_m, rms, rtol=1e-12)
        f = (tr.result.y[0] - tr.result.r)[-200:]  # steady state: the last revolution
        assert m[name].form_error_pv_m == pytest.approx(np.max(f) - np.min(f), rel=1e-12)
        assert m[name].form_error_rms_m == pytest.approx(np.sqrt(np.mean(f**2)), rel=1e-12)
        assert m[name].max_abs_error_m == pytest.approx(np.max(np.abs(f)), rel=1e-12)
        late = np.flatnonzero(mx > 1.25 * mx[-1])
        assert m[name].converged_revolution == (1 if late.size == 0 else late[-1] + 2)
        assert m[name].error_growth == pytest.approx(mx[-1] / mx[-2], rel=1e-12)
    assert m["pid+rc"].error_ratio == pytest.approx(
        m["pid+rc"].max_abs_error_m / m["pid"].max_abs_error_m, rel=1e-12)
    assert m["pid+rc"].error_ratio < 0.1 and m["pid"].error_ratio is None


def test_form_error_map_bins(quick):
    """The map is the mean of y - r over each (revolution, 2-degree) bin."""
    plant, c = quick
    res = check(plant, c, options=VerifyOptions(scenarios=("periodic",), revolutions=4,
                                                hysteresis=0.0))
    tr = res.plants[0].periodic["pid+rc"]
    fm = tr.form_map
    f = tr.result.y[0] - tr.result.r
    t = tr.result.t
    phase = np.mod(2 * np.pi * 250.0 * t, 2 * np.pi)
    for rev, col in ((0, 0), (2, 45), (3, 179)):
        sel = (np.arange(f.size) // 200 == rev) & (np.floor(phase / (2 * np.pi) * 180) == col)
        assert fm.error_m[rev, col] == pytest.approx(np.mean(f[sel]), rel=1e-12)
    assert fm.error_m.shape == (4, 180) and fm.radius_m is None


def test_surface_example_gives_its_map_and_figures(quick, tmp_path: Path):
    """The micro-grid of the example (0.25 mm radius here, 250 revolutions per second): PV
    and RMS of the form error are those of the simulated error, the map and the convergence
    are figures of the HTML report, and the CLI reports the surface."""
    from fts_tool.plots import figure_bytes
    from fts_tool.plots.html import report_html
    from fts_tool.plots.verify import verify_figures

    plant, c = quick
    small = Surface(0.25e-3, load_surface(MICROGRID).terms, name="micro-grid")
    res = check(plant, c, options=VerifyOptions(scenarios=("periodic",), revolutions=6,
                                                surface=small, feed_m=1e-6, hysteresis=0.0))
    m = res.artefact.metrics.periodic["pid+rc"]
    tr = res.plants[0].periodic["pid+rc"]
    f = (tr.result.y[0] - tr.result.r)[-200:]
    assert m.reference == "surface" and m.surface == "micro-grid" and m.feed_m == 1e-6
    assert m.form_error_pv_m == pytest.approx(np.ptp(f), rel=1e-12)
    assert m.form_error_rms_m == pytest.approx(np.sqrt(np.mean(f**2)), rel=1e-12)
    assert tr.form_map.radius_m is not None
    assert tr.form_map.radius_m[0] == pytest.approx(0.25e-3 - 0.5e-6, rel=1e-3)
    figs = verify_figures(res)
    periodic = {k: v for k, v in figs.items() if "form_error" in k or "periodic" in k}
    assert set(periodic) == {"form_error_pid", "form_error_pid_rc", "periodic_convergence"}
    assert figure_bytes(periodic["form_error_pid_rc"], "png")[:4] == b"\x89PNG"
    page = report_html(res.artefact, {"form_error_pid_rc": periodic["form_error_pid_rc"]})
    assert "form_error_pid_rc" in page and "form error PV / RMS" in page and "<svg" in page
    pfile = write_json(tmp_path / "plant.json", FTS_PLANT)
    cfile = tmp_path / "c.json"
    cfile.write_text(dumps_artefact(c))
    sfile = tmp_path / "grid.toml"
    sfile.write_text(MICROGRID.read_text().replace("1e-3", "0.25e-3"))
    r = run_fts("verify", str(pfile), str(cfile), "--scenario", "periodic", "--surface",
                str(sfile), "--feed", "1um", "--revolutions", "4", "--hysteresis", "0", "-o",
                str(tmp_path / "r.json"))
    assert r.code == 0, r.stderr
    assert "form error PV / RMS" in r.stderr
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["schema"] == "fts.report/4"
    assert rep["plants"][0]["metrics"]["periodic"]["pid+rc"]["reference"] == "surface"


def test_spec_file_limits_for_the_periodic_scenario(quick, tmp_path: Path):
    plant, c = quick
    spec = tmp_path / "req.toml"
    spec.write_text("[requirements.scenarios.periodic]\nerror_ratio_max = 0.1\n"
                    "convergence_revolutions_max = 50\nform_error_pv_max_m = 1e-12\n")
    req = load_requirements(spec)
    assert req.scenario_limit("periodic", "error_ratio_max") == 0.1
    rep = check(plant, c, req, VerifyOptions(scenarios=("periodic",), revolutions=8)).artefact
    by = {ch.name: ch for ch in rep.checks}
    assert by["error_ratio[pid+rc/periodic]"].passed
    assert by["converged_revolution[pid+rc/periodic]"].passed
    assert not by["form_error_pv[pid+rc/periodic]"].passed and not rep.passed
    assert by["error_growth[pid/periodic]"].kind == "gate"
    spec.write_text("[requirements.scenarios.periodic]\nsettling_time_max_s = 1\n")
    with pytest.raises(InputError, match="unknown key 'settling_time_max_s'"):
        load_requirements(spec)


@pytest.mark.parametrize(("args", "needle"), [
    (["--harmonics", "3"], "--harmonics: has no effect without --scenario periodic"),
    (["--scenario", "periodic", "--feed", "2um"], "--feed: has no effect without --surface"),
    (["--scenario", "periodic", "--surface", str(MICROGRID), "--harmonics", "3"],
     "--harmonics"),
    (["--scenario", "periodic", "--revolutions", "2"], "--revolutions"),
    (["--scenario", "periodic", "--harmonics", "400"], "Nyquist"),
    (["--scenario", "periodic", "--duration-s", "0.1"], "--duration-s: has no effect"),
    (["--scenario", "periodic", "--monte-carlo", "3"], "--monte-carlo"),
    (["--scenario", "periodic", "--spindle-rpm", "-5"], "--spindle-rpm"),
])
def test_cli_periodic_option_errors(tmp_path: Path, args, needle):
    pfile = write_json(tmp_path / "plant.json", FTS_PLANT)
    cfile = write_json(tmp_path / "c.json", {"schema": "fts.controller/4",
                                             "feedback": {"num": [3e4], "den": [1.0, 0.0]}})
    out = tmp_path / "r.json"
    r = run_fts("verify", str(pfile), str(cfile), "-o", str(out), *args)
    assert r.code == 2 and one_line_error(r) and needle in r.stderr, r.stderr
    assert not out.exists()


def test_verify_rechecks_the_condition_on_its_plants(quick):
    """verify re-checks the repetitive controller's condition on the loop that runs on each
    plant it is given: on the design plant it is the design's value; a learning gain of 1.8
    (designed with no margin) on the plant with 30 us more delay breaks it (above 1: the gate
    fails), and python-control (tests/reference) finds the same values."""
    plant, c = quick
    quiet = VerifyOptions(hysteresis=0.0, scenarios=("step",), continuous=False)
    rep = check(plant, c, options=quiet).artefact
    assert rep.metrics.repetitive.worst == pytest.approx(c.repetitive.worst_condition, rel=1e-6)
    assert "periodic scenario only" in " ".join(rep.warnings)
    bold = design_repetitive(tune_pid(plant, method="lp", dob_cutoff_hz=None,
                                      ff_cutoff_hz=None).artefact, plant, repetitive_hz=250.0,
                             repetitive_gain=1.8, repetitive_margin=0.0).artefact
    late = json.loads(json.dumps(FTS_PLANT))
    late["model"]["delay_s"] = 30e-6
    rep = check(parse_artefact(late, "plant"), bold, options=quiet).artefact
    by = {ch.name: ch for ch in rep.checks}
    assert not by["repetitive_stable"].passed and by["repetitive_stable"].kind == "gate"
    worst, at = ref.worst(late, json.loads(dumps_artefact(bold)), [3215.0])["model"]
    assert worst > 1.0 and rep.metrics.repetitive.worst == pytest.approx(worst, abs=2e-3)


def test_report_v3_is_upgraded():
    from .test_report import V2

    data = {**{k: v for k, v in V2.items() if k != "metrics"}, "schema": "fts.report/3",
            "plants": [{"name": "p", "passed": True, "metrics": V2["metrics"]}],
            "settings": {"strategy": "pid", "requirements_source": "none"}}
    r = parse_artefact(data, "report")
    assert r.schema_ == "fts.report/4" and r.metrics.periodic is None


# ---- acceptance (issue 26): the Eq. 19 rig, default design, 12 % hysteresis, 50 kHz ----

@pytest.fixture(scope="module")
def rig():
    plant = parse_artefact(FTS_PLANT, "plant")
    c = tune_pid(plant).artefact
    return plant, design_repetitive(c, plant, repetitive_hz=100.0).artefact


@pytest.mark.slow
@pytest.mark.parametrize("harmonics", [1, 10])
def test_acceptance_error_tenfold_smaller_within_50_periods(rig, harmonics):
    """The 5 um, 100 Hz sine (FTS paper Fig. 7) and a 10-harmonic reference of the same
    peak: the steady-state max error with the repetitive controller is at most 0.1 x that of
    the same loop without it, and every revolution from the 50th on is already there."""
    plant, c = rig
    res = check(plant, c, options=VerifyOptions(scenarios=("periodic",), revolutions=60,
                                                harmonics=harmonics, hysteresis=0.12))
    base = res.plants[0].periodic["pid+ff+dob"]
    rc = res.plants[0].periodic["pid+ff+dob+rc"]
    e_base, e_rc = base.result.error[0], rc.result.error[0]
    steady = slice(-6 * 500, None)
    without = np.max(np.abs(e_base[steady]))
    per_rev, _ = _per_revolution(e_rc, 500)
    if harmonics == 1:
        assert 0.18e-6 < without < 0.25e-6  # fts's default design today: ~0.2 um
    assert np.max(np.abs(e_rc[steady])) <= 0.1 * without
    assert np.all(per_rev[49:] <= 0.1 * without)
    m = res.artefact.metrics.periodic["pid+ff+dob+rc"]
    assert m.converged_revolution is not None and m.converged_revolution <= 50


@pytest.mark.slow
def test_acceptance_non_integer_period(rig):
    """123 Hz at 50 kHz: N = 406.5 samples, the fractional delay; the same criterion."""
    plant, _ = rig
    c = design_repetitive(tune_pid(plant).artefact, plant, repetitive_hz=123.0).artefact
    assert c.repetitive.interpolation == "lagrange3"
    res = check(plant, c, options=VerifyOptions(scenarios=("periodic",), revolutions=60))
    m = res.artefact.metrics.periodic
    assert m["pid+ff+dob+rc"].error_ratio <= 0.1
    assert max(m["pid+ff+dob+rc"].per_revolution_max_abs_error_m[49:]) <= \
        0.1 * m["pid+ff+dob"].max_abs_error_m
