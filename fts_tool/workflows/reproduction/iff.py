"""IFF paper rows (Teo et al. 2014): the example system of Sec. 5 (Eqs. 8-27, Table 1) and
the objective-lens positioner of Sec. 6 (Eq. 34, Table 2, Eq. 36)."""

from __future__ import annotations

import math
from typing import Any

from .table import Row, Section, pct, sci

__all__ = ["iff_section", "example_plant", "lens_plant", "eq34_closed_form", "TABLE2"]

T_IFF = "`tests/tuning/test_iff.py`"
# Table 2 (numerical, read off the paper's root locus): beta -> (zeta_max, K_d2)
TABLE2 = {0.0: (0.33, 1700), -0.1: (0.36, 1840), -0.2: (0.39, 2060), -0.3: (0.44, 2160),
          -0.4: (0.49, 2350), -0.5: (0.57, 2500), -0.6: (0.68, 2840), -0.7: (0.85, 3300)}
EQ34 = {"num": [2.141, 736.4, 6.072e6], "den": [1.0, 214.0, 5.606e6]}
EQ36_ZERO_RAD_S = 2914.0


def example_plant() -> Any:
    """Sec. 5: M_p = 0.25 kg, k_f = 300 N/um, K_a = 100 N/um, c_f = 10 N s/m.

    Returns
    -------
    Plant
        A plant artefact holding only the single-DOF ``physical`` parameters (SI: 0.25 kg,
        3e8 N/m, 1e8 N/m, 10 N s/m), with input and output units both m.
    """
    from ...artefacts import PhysicalParams, Plant

    phys = PhysicalParams(mass_kg=0.25, flexure_stiffness_n_per_m=300e6,
                          actuator_stiffness_n_per_m=100e6, damping_n_s_per_m=10.0)
    return Plant(units={"input": "m", "output": "m"}, physical=phys)


def lens_plant() -> Any:
    """Sec. 6: Eq. 34 as the force model, a second-order position model with its poles.

    Returns
    -------
    Plant
        A plant artefact whose ``force_model`` is Eq. 34,
        (2.141 s^2 + 736.4 s + 6.072e6) / (s^2 + 214 s + 5.606e6), and whose position ``model``
        is 1 / (s^2 / 5.606e6 + 214 s / 5.606e6 + 1): Eq. 34's poles with unit DC gain;
        default units.
    """
    from ...artefacts import Plant, PlantModel

    return Plant(model=PlantModel(num=[1.0], den=[1 / 5.606e6, 214 / 5.606e6, 1.0]),
                 force_model=PlantModel(**EQ34))


def eq34_closed_form() -> dict[str, float]:
    """Eqs. 11-12 applied to Eq. 34 as stated (damping neglected, as Eqs. 11-12 assume): the
    pole w^2 = 5.606e6 and zero z^2 = 6.072e6/2.141 as a single-DOF system (M = 1, k = w^2,
    k_f = z^2), through fts's closed forms; ``integrator_gain`` = K_d1 / g_inf, the gain of
    C = K/s.

    Returns
    -------
    dict of str to float
        ``pole_rad_s`` (w, rad/s), ``zero_rad_s`` (z, rad/s), ``damping_max`` ((w - z) / 2z,
        Eq. 11), ``gain`` (K_d1 = w sqrt(w / z), rad/s, Eq. 12) and ``integrator_gain``
        (K_d1 / 2.141, Eq. 34's high-frequency gain g_inf).
    """
    from ...lti import SingleDof
    from ...tuning.iff_closed_form import ciff_closed_form

    w2 = EQ34["den"][2] / EQ34["den"][0]
    z2 = EQ34["num"][2] / EQ34["num"][0]
    cf = ciff_closed_form(SingleDof(mass_kg=1.0, flexure_stiffness_n_per_m=z2,
                                    actuator_stiffness_n_per_m=w2 - z2, damping_n_s_per_m=0.0))
    return {**cf, "integrator_gain": cf["gain"] / EQ34["num"][0]}


def _example_rows() -> tuple[list[Row], Any]:
    from ...systems import single_dof
    from ...tuning.iff import tune_iff
    from ...tuning.iff_closed_form import ciff_closed_form

    plant = example_plant()
    cf = ciff_closed_form(single_dof(plant.physical))
    rows = [
        Row("ω1, z1 (Eq. 28)", "6.37 kHz, 5.5 kHz",
            f"{cf['pole_rad_s'] / (2 * math.pi) / 1e3:.3f} kHz, "
            f"{cf['zero_rad_s'] / (2 * math.pi) / 1e3:.3f} kHz", "reproduced", "", T_IFF),
        Row("CIFF K_d1, ζ_max (Eqs. 11–12)", "4.3e4, 0.077",
            f"{sci(cf['gain'])}, {cf['damping_max']:.4f}", "reproduced", "", T_IFF),
    ]
    designs = {}
    for zd, beta, k in ((0.5, "−6.67e7", "5.65e4"), (0.707, "−6.98e7", "6.21e4"),
                        (0.9, "−7.13e7", "6.69e4")):
        c = tune_iff(plant, damping=zd, integral_gain=4e10 if zd == 0.707 else None,
                     loop="continuous").artefact
        designs[zd] = c
        assert c.iff is not None
        rows.append(Row(f"Table 1, ζ_d = {zd}: β, K_d2, ζ of the damped poles",
                        f"{beta}, {k}, {zd}", f"{sci(c.iff.beta)}, {sci(c.iff.gain)}, "
                        f"{c.iff.damping_achieved:.3f}", "reproduced",
                        "Eqs. 13–17; the damping is that of the closed damping loop's poles",
                        T_IFF))
    return rows, designs[0.707]


def _tracking_rows(c: Any) -> list[Row]:
    assert c.iff is not None and c.tracking is not None and c.predicted is not None
    i = c.tracking.integral
    assert i is not None and c.iff.closed_form is not None
    assert i.eq25_bound_product is not None and i.stability_bound_gain is not None
    true_product = c.iff.gain * i.stability_bound_gain
    ka = example_plant().physical.actuator_stiffness_n_per_m
    return [
        Row("extra pole p (Eq. 27), ζ_d = 0.707", "Eq. 27 (Cardano) = the real root of the "
            "damping loop's cubic", f"{sci(c.iff.closed_form.extra_pole_cardano_rad_s)} rad/s "
            f"(Cardano) = {sci(c.iff.extra_pole_rad_s)} (root)", "reproduced", "", T_IFF),
        Row("integral tracking K_t1 = 4e10: GM, bandwidth", "20 dB, 400 Hz",
            f"{i.gain_margin_db:.1f} dB, {i.bandwidth_hz:.0f} Hz", "reproduced",
            "the paper's figures are rounded / read off plots", T_IFF),
        Row("Eq. 25 stability bound on K_d K_t1, ζ_d = 0.707",
            f"K_d K_t1 < {sci(i.eq25_bound_product)} (Eq. 25 evaluated)",
            f"the loop that gives the 20.9 dB above is unstable beyond K_d K_t1 = "
            f"{sci(true_product)} (K_d2 × K_t1 × GM): the printed bound is "
            f"{sci(i.eq25_bound_product / true_product)} times too large", "does not reproduce",
            f"Eq. 20's numerator K_t1 K_d1 omits the K_a (= {sci(ka, 2)} N/m) of F_a = K_a δ "
            "that Eqs. 21–24's denominator carries; with it the Routh condition is Eq. 25 "
            "divided by K_a. The paper's gains (6.21e4 × 4e10) satisfy both", T_IFF),
        Row("structured PI (Eq. 27) at PM ≥ 60°: bandwidth", "1200 Hz",
            f"{c.predicted.bandwidth_hz:.0f} Hz (GM {c.predicted.gain_margin_db:.1f} dB, "
            f"crossover {c.predicted.crossover_hz:.0f} Hz)", "does not reproduce",
            "from the paper's stated model, the largest gain meeting PM ≥ 60° reaches this "
            "bandwidth; the paper's 1200 Hz implies a lower gain it does not state", T_IFF),
    ]


def _lens_rows() -> list[Row]:
    from ...lti import damping_loop_poles
    from ...systems import force_loop_plant
    from ...tuning.iff import tune_iff

    cf = eq34_closed_form()
    lens = lens_plant()
    cl = tune_iff(lens, classical=True, loop="continuous").artefact
    assert cl.iff is not None
    ours = {}
    for beta in TABLE2:
        if beta == 0.0:
            ours[beta] = (cl.iff.classical.damping_max, cl.iff.classical.integrator_gain)
        else:
            d = tune_iff(lens, beta=beta, loop="continuous").artefact.iff
            assert d is not None
            ours[beta] = (d.damping_achieved, d.integrator_gain)
    fp = force_loop_plant(lens)
    beta6, k6 = -0.6, TABLE2[-0.6][1]
    poles = damping_loop_poles(fp, k6 * (fp.force_hf_gain + beta6), beta6)
    p_real = float(-poles[abs(poles.imag) <= 1e-9 * abs(poles)].real.min())
    zl = " / ".join(f"{v[0]:.2f}" for v in TABLE2.values())
    kl = " / ".join(f"{v[1]:.0f}" for v in TABLE2.values())
    return [
        Row("Eq. 34 CIFF by Eqs. 11–12 as the paper states them: K, ζ", "1500, 0.3",
            f"{cf['integrator_gain']:.0f} (K_d1 = {cf['gain']:.0f} rad/s), "
            f"{cf['damping_max']:.3f}", "does not reproduce",
            f"Eq. 34's pole {cf['pole_rad_s']:.0f} rad/s and zero {cf['zero_rad_s']:.0f} rad/s "
            f"(from its coefficients) give (ω − z)/2z = {cf['damping_max']:.3f}; 0.3 does not "
            "come from Eqs. 11–12", "`tests/test_reproduction.py`"),
        Row("Eq. 34 CIFF, root-locus optimum of C = K/s on Eq. 34 (its damping kept): K, ζ",
            "1500, 0.3", f"{cl.iff.classical.integrator_gain:.0f}, "
            f"{cl.iff.classical.damping_max:.3f}", "reproduced",
            "the reading that gives the paper's numbers: the numerical optimum, not Eqs. "
            "11–12 (the paper does not say how it computed them)", T_IFF),
        Row("Table 2 (OIFF on the lens), β = 0, −0.1, …, −0.7: ζ_max", zl,
            " / ".join(f"{v[0]:.2f}" for v in ours.values()), "does not reproduce",
            "Table 2 was read off the paper's root locus (Fig. 19), which is not Eq. 34's: "
            "already at β = 0 it gives 1700 / 0.33 where Eq. 34 gives the row above; the paper "
            "does not print the model it used", T_IFF),
        Row("… K_d2 (gain of C = K/s)", kl, " / ".join(f"{v[1]:.0f}" for v in ours.values()),
            "does not reproduce", "as above", T_IFF),
        Row("Eq. 36 zero: the extra real pole of the damping loop, β = −0.6, K_d2 = 2840 "
            "(Table 2)", "2914 rad/s", f"{p_real:.0f} rad/s ({pct(p_real, EQ36_ZERO_RAD_S)})",
            "reproduced", "Eq. 34 with the paper's own β and K_d2 (read as the gain of "
            "C = K/s, as Table 2's β = 0 row is); to the 3 % a gain read off a plot allows",
            T_IFF),
    ]


def iff_section() -> Section:
    """The IFF paper's rows.

    Tunes fts's IFF designs (continuous loop) on the Sec. 5 example plant (Eq. 28, Eqs. 11-12,
    Table 1 at zeta_d = 0.5, 0.707 and 0.9, the tracking loop of the 0.707 design) and on the
    Sec. 6 lens plant (Eq. 34's classical IFF, Table 2's OIFF at each beta, the Eq. 36 zero).

    Returns
    -------
    Section
        "IFF paper (Teo et al. 2014)" with every row, in that order.
    """
    rows, c707 = _example_rows()
    rows += _tracking_rows(c707) + _lens_rows()
    return Section("IFF paper (Teo et al. 2014)", rows)
