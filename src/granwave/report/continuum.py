"""The report's distributed-body cases (Paper A, Figs. 2-8), in the units it printed.

The scan garbled some exponents; we read them as the reference file does:
periodic alpha_ee = 1e9 lb, Lambda_e = 3e5 lb/in^2, Lambda_ee = -1e8 (printed "-108 lb/in",
taken as lb/in^2 so that E~ of eq. 7 is a stress); periodic-exponential alpha_e = +7.3e6 lb
(printed "73 x 10^5").  The granule density is not given: quartz, 2650 kg/m^3.
"""

from __future__ import annotations

import numpy as np

from granwave.continuum import dbt
from granwave.report.reproduce import Part
from granwave.units import to_si

CONSTITUTIVE = {
    "periodic": ("-450 lbf", "1e9 lbf", "3e5 lbf/in^2", "-1e8 lbf/in^2"),
    "exponential": ("-8e6 lbf", "4.8e8 lbf", "3e5 lbf/in^2", "-1.0 lbf/in^2"),
    "periodic-exponential": ("7.3e6 lbf", "5e8 lbf", "3e5 lbf/in^2", "-750 lbf/in^2"),
}
GRANULE_DENSITY = "2650 kg/m^3"
A0 = ("5e3 in/s^2", "1e4 in/s^2", "5e4 in/s^2")
INCH = to_si("1 in", "m")


def constitutive(kind: str, granule_density: str | float = GRANULE_DENSITY) -> dbt.Constitutive:
    ae, aee, le, lee = CONSTITUTIVE[kind]
    return dbt.Constitutive(to_si(ae, "N"), to_si(aee, "N"), to_si(le, "Pa"), to_si(lee, "Pa"),
                            to_si(granule_density, "kg/m**3"))


def distribution(kind: str, v_a=None, l=None, v_b=None, b=None) -> dbt.VolumeDistribution:
    """A distribution with the report's parameters; lengths in m (give SI or use to_si)."""
    if kind == "periodic":
        return dbt.periodic(v_a, l)
    if kind == "exponential":
        return dbt.exponential(v_b, b)
    return dbt.periodic_exponential(v_a, l, v_b, b)


def figure_cases():
    """The parameter families of Figs. 2-8: (figure, kind, label, distribution kwargs, a0 list)."""
    l1, l2 = 0.1 * INCH, 0.2 * INCH
    b1, b2 = 0.72 / INCH, 2.16 / INCH
    a0 = [to_si(a, "m/s**2") for a in A0]
    return [
        ("fig2", "periodic", [(f"v_a={v}", dict(v_a=v, l=l1)) for v in (0.7, 0.8, 0.9)], None),
        ("fig3", "periodic", [(f"l={l / INCH:g} in", dict(v_a=0.8, l=l)) for l in (0.1 * INCH, l2, 0.3 * INCH)],
         None),
        ("fig4a", "periodic", [("v_a=0.7, l=0.1 in", dict(v_a=0.7, l=l1))], a0),
        ("fig4b", "periodic", [("v_a=0.8, l=0.1 in", dict(v_a=0.8, l=l1))], a0),
        ("fig4c", "periodic", [("v_a=0.8, l=0.2 in", dict(v_a=0.8, l=l2))], a0),
        ("fig5", "exponential", [(f"v_b={v}", dict(v_b=v, b=b1)) for v in (0.65, 0.75, 0.85)], None),
        ("fig6a", "exponential", [("v_b=0.75", dict(v_b=0.75, b=b1))], a0),
        ("fig6b", "exponential", [("v_b=0.65", dict(v_b=0.65, b=b1))], a0),
        ("fig7", "periodic-exponential", [(f"v_b={v}", dict(v_a=0.992, l=l1, v_b=v, b=b2)) for v in (0.65, 0.75)],
         None),
        ("fig8a", "periodic-exponential", [("v_b=0.75", dict(v_a=0.992, l=l1, v_b=0.75, b=b2))], a0),
        ("fig8b", "periodic-exponential", [("v_b=0.65", dict(v_a=0.992, l=l1, v_b=0.65, b=b2))], a0),
    ]


DEPTH = 2.0 * INCH


def speed_profile(kind, depth=DEPTH, n=2000, **params):
    d = distribution(kind, **params)
    c = constitutive(kind)
    x = np.linspace(depth / n, depth, n)
    return x, dbt.average_speed(c, d, x), dbt.fast_speed(c, d, x)


def amplitude_profile(kind, a0, depth=DEPTH, n=4000, **params):
    """a at n + 1 equal depths of [0, depth]; the solver's steps follow the distribution (dbt.amplitude)."""
    d = distribution(kind, **params)
    c = constitutive(kind)
    x = np.linspace(0.0, depth, n + 1)
    return x, dbt.amplitude(c, d, np.asarray(a0, float), x)


def plot_figures(folder, kinds=None):
    """Figs. 2-8 of Paper A as PNG files (speed or amplitude vs depth in inches); returns the paths.

    ``kinds``: only the figures of these constitutive kinds (None: every figure)."""
    from matplotlib.figure import Figure

    from granwave.io.figures import save

    drawn = {}
    for fig, kind, family, a0 in figure_cases():
        if kinds is not None and kind not in kinds:
            continue
        f = Figure(figsize=(5, 3.4), dpi=110)
        ax = f.subplots()
        for label, params in family:
            if a0 is None:
                x, avg, _ = speed_profile(kind, **params)
                ax.plot(x / INCH, avg / INCH, label=label)
                ax.set_ylabel("average wave speed (in/s)")
            else:
                x, a = amplitude_profile(kind, a0, **params)
                for k, a00 in enumerate(a0):
                    ax.plot(x / INCH, a[:, k] / INCH, label=f"a0 = {a00 / INCH:.0e} in/s^2")
                ax.set_ylabel("amplitude (in/s^2)")
                ax.set_yscale("log")
        ax.set_xlabel("depth X (in)")
        ax.set_title(f"Paper A {fig}: {kind}", fontsize=9)
        ax.legend(fontsize=7)
        f.tight_layout()
        drawn[f"paperA_{fig}.png"] = f
    return save(drawn, folder)


def _rel_steps(values):
    v = np.asarray(values, float)
    return (v[1:] - v[:-1]) / v[:-1]


def kind_of(rid: str) -> str:
    """The constitutive kind a `dbt.` id is about (the amplitude claims are the periodic body's)."""
    group = rid.split(".")[1]
    return "periodic" if group == "amplitude" else group.replace("_", "-")


def reproduce(ids=None) -> Part:
    """The `dbt.` figures of the reference file: each trend decided by a stated measure.

    All of them: together they take a fraction of a second.  ``ids`` (None: every id) picks the kinds
    whose Paper A figures are drawn (the part's figure data: those kinds).
    """
    l1 = 0.1 * INCH
    a0 = [to_si(a, "m/s**2") for a in A0]
    out = {}

    end = [speed_profile("periodic", v_a=v, l=l1)[1][-1] for v in (0.9, 0.8, 0.7)]
    steps = _rel_steps(end)
    out["dbt.periodic.speed_falls_with_porosity"] = dict(
        computed=bool(np.all(steps < 0)), measure="relative change of the average speed at X = 2 in as v_a goes "
        "0.9 -> 0.8 -> 0.7 (all < 0 means it falls)", measure_value=steps.tolist())

    end = [speed_profile("periodic", v_a=0.8, l=l * INCH)[1][-1] for l in (0.1, 0.2, 0.3)]
    steps = _rel_steps(end)
    out["dbt.periodic.speed_rises_with_l"] = dict(
        computed=bool(np.all(steps > 0)), measure="relative change of the average speed at X = 2 in as l goes "
        "0.1 -> 0.2 -> 0.3 in (all > 0 means it rises)", measure_value=steps.tolist())

    x, avg, _ = speed_profile("periodic", depth=40 * l1, n=4000, v_a=0.8, l=l1)
    early = np.ptp(avg[x <= 2 * l1]) / avg[-1]
    late = np.ptp(avg[x >= 20 * l1]) / avg[-1]
    out["dbt.periodic.speed_settles"] = dict(
        computed=bool(early > 0.01 and late < 0.2 * early),
        measure="relative range of the average speed over the first 2 periods vs over periods 20-40 "
        "(settles: early > 1 % and late < early / 5)", measure_value=[float(early), float(late)],
        kind="holds by construction", why="the running mean of a periodic function always settles, for any "
        "parameters")

    _, a = amplitude_profile("periodic", a0, v_a=0.7, l=l1)
    ratio = a[-1] / np.asarray(a0)
    out["dbt.amplitude.higher_a0_decays_faster"] = dict(
        computed=bool(np.all(np.diff(ratio) < 0)), measure="a(2 in)/a0 for a0 = 5e3, 1e4, 5e4 in/s^2 "
        "(periodic, v_a = 0.7, l = 0.1 in); decreasing means faster decay", measure_value=ratio.tolist())

    r = [amplitude_profile("periodic", a0[1], v_a=v, l=l1)[1][-1] / a0[1] for v in (0.7, 0.8)]
    out["dbt.amplitude.porosity_decays_faster"] = dict(
        computed=bool(r[0] < r[1]), measure="a(2 in)/a0 at a0 = 1e4 in/s^2 for v_a = 0.7 and 0.8, l = 0.1 in",
        measure_value=[float(q) for q in r])

    r = [amplitude_profile("periodic", a0[1], v_a=0.8, l=l * INCH)[1][-1] / a0[1] for l in (0.1, 0.2)]
    out["dbt.amplitude.larger_l_less_attenuation"] = dict(
        computed=bool(r[1] > r[0]), measure="a(2 in)/a0 at a0 = 1e4 in/s^2 for l = 0.1 and 0.2 in, v_a = 0.8",
        measure_value=[float(q) for q in r])

    x, _, local = speed_profile("exponential", v_b=0.75, b=0.72 / INCH)
    out["dbt.exponential.speed_rises_with_depth"] = dict(
        computed=bool(np.all(np.diff(local) > 0)), measure="smallest step of the local fast speed over 0-2 in "
        "(v_b = 0.75, B = 0.72/in; > 0 means it rises everywhere), m/s", measure_value=float(np.diff(local).min()))

    end = [speed_profile("periodic-exponential", v_a=0.992, l=l1, v_b=v, b=2.16 / INCH)[1][-1] for v in (0.65, 0.75)]
    out["dbt.periodic_exponential.speed_lower_when_porous"] = dict(
        computed=bool(end[0] < end[1]), measure="average speed at X = 2 in for v_b = 0.65 and 0.75, m/s",
        measure_value=[float(e) for e in end],
        note_if_false="with alpha_e = +7.3e6 lb as printed, a steeper v gradient (more porous surface) "
        "raises U_F (eq. 12): the printed sign or exponent of alpha_e may be garbled; a negative alpha_e of "
        "this size breaks eq. 13")
    kinds = set(CONSTITUTIVE) if ids is None else {kind_of(i) for i in ids if i.startswith("dbt.")}
    return Part(out, kinds, lambda kinds, folder: plot_figures(folder, kinds))
