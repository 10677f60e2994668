"""The report's rock-media figures (Paper I): `rock.` ids (Paper H's `contact.` ids: ``report.contact``).

Paper I (white Vermont marble chains): the Brazilian tests of Table A, the gauge
averaging error of Fig. 5, the wavelength, and the repeated-loading speed.
The marble chains' speeds are calibration targets (granwave.rock.marble), said so
in each row.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwave.materials import HOMALITE_100
from granwave.rock import brazil, contact_size, gauges, hertz_gauge, marble
from granwave.report.reproduce import Part, asked, measured_values

INCH = 0.0254
GAUGE_HEIGHTS = (1e-3, 2e-3, 4e-3, 7e-3)


@dataclass(frozen=True)
class Grade:
    name: str
    target_speed: float | None        # m/s, Paper I (calibration target)
    grain_size: float | None = None   # m, where the text gives it


# Paper I's figures the marble chains are calibrated to
GRADES = {"A": Grade("A", 1210.0, 0.32e-3), "B": Grade("B", None), "C": Grade("C", 1425.0), "D": Grade("D", 1525.0)}
NINE_DISK_DROP = 1 - 0.25             # "attenuates to 25% of its peak value in the next nine disks"
UNDAMAGED_SPEED = 1080.0              # the repeated-loading chain before its first shock
SPEED_AFTER_FIRST = 1400.0
TERMINAL_SPEED = 1450.0


def _averaging(out: dict, figs: dict) -> None:
    mat = marble.CALCITE
    b = hertz_gauge.half_width_of(marble.PEAK, mat, marble.RADIUS, marble.THICKNESS)
    lengths = {z: np.linspace(0.05 * z, min(1.9 * z, 8e-3), 24) for z in GAUGE_HEIGHTS}
    curves = {z: [hertz_gauge.averaging_error(z, L, b, mat, marble.RADIUS) for L in ls] for z, ls in lengths.items()}
    target = measured_values()["rock.gauge_averaging_error"]
    z = marble.GAUGE_HEIGHT
    implied = hertz_gauge.length_for_error(target, z, b, mat, marble.RADIUS)
    implied_10x = hertz_gauge.length_for_error(target, z, hertz_gauge.half_width_of(
        10 * marble.PEAK, mat, marble.RADIUS, marble.THICKNESS), mat, marble.RADIUS)
    standard = {f"{name} gauge ({1e3 * L:.2f} mm)": abs(hertz_gauge.averaging_error(z, L, b, mat, marble.RADIUS))
                for name, L in (("1/16 in", INCH / 16), ("1/8 in", INCH / 8))}
    inv = hertz_gauge.invert(hertz_gauge.gauge_strain(marble.PEAK, z, mat, marble.RADIUS, marble.THICKNESS), z, mat,
                             marble.RADIUS, marble.THICKNESS, gauge_length=implied)
    near = hertz_gauge.invert(hertz_gauge.gauge_strain(marble.PEAK, 1e-3, mat, marble.RADIUS, marble.THICKNESS), 1e-3,
                              mat, marble.RADIUS, marble.THICKNESS, gauge_length=INCH / 16)
    out["rock.gauge_averaging_error"] = dict(
        computed=abs(hertz_gauge.averaging_error(z, implied, b, mat, marble.RADIUS)), status="calibration_target",
        variants=standard,
        measure="strain of Paper I eq. 4 (beta = 0) averaged over an L x L grid of 100 x 100 points centred 7 mm above "
                "the contact, against its centre value; L solved so the error is the report's 2 % (the text does not "
                "give its gauge size)",
        measure_value={"implied gauge length L, m": implied, "same at 10 x the load, m": implied_10x,
                       "half-width b, m": b, "error of a 1/16 in gauge at z = 1 mm": abs(near.averaging_error),
                       "inversion condition d lnF / d ln eps at 7 mm": inv.condition,
                       "inversion condition at 1 mm": near.condition},
        reason=f"the 2 % implies a gauge grid of L = {1e3 * implied:.2f} mm at 7 mm, close to a standard 1/8 in grid; "
               "in the far field the error depends on L/z only, not on the load. The inversion itself is well "
               f"conditioned at every height (d ln F / d ln eps = {inv.condition:.2f} at 7 mm, {near.condition:.2f} at "
               f"1 mm); near the contact it is the averaging error that blows up "
               f"({abs(near.averaging_error):.0%} for a 1/16 in gauge at 1 mm)")
    zs = np.linspace(0.02e-3, 8e-3, 300)
    widths = [0.5e-3, 1e-3, 2e-3, 3e-3]
    figs["averaging"] = {"lengths": lengths, "curves": curves, "implied": implied,
                         "profiles": (zs, {bb: hertz_gauge.strain(zs, bb, mat, marble.RADIUS) for bb in widths})}


def _brazil(out: dict, figs: dict) -> None:
    a = brazil.table_a()
    av = brazil.averages(a)
    notes = brazil.data_checks()
    out["rock.brazilian_average_marble_C"] = dict(
        computed=av["C"]["mean"], kind="arithmetic", why="the mean of the report's own four printed tests",
        measure="mean of Table A's four splitting tests of marble C (sigma = 2 P / (pi D T), Paper I eq. 5), "
                "as printed",
        measure_value={g: {k: v[k] for k in ("mean", "std", "cv", "printed_average")} for g, v in av.items()},
        reason="agrees with the printed average; the data checks: " + "; ".join(notes))
    figs["brazil"] = {"series": brazil.residual_series(), "averages": av, "notes": notes}


def _chains(out: dict, figs: dict, progress) -> None:
    measured = measured_values()
    grades = {}
    for name, g in GRADES.items():
        if g.target_speed is None:
            continue
        kn, cn, cal = marble.calibrate_chain(g.target_speed, NINE_DISK_DROP)
        res = marble.simulate(kn, cn)
        allg = gauges.analyse(marble.gauge_record(res, range(marble.ATTENUATION_OVER + 2)))
        four = gauges.analyse(marble.gauge_record(res))
        grades[name] = {"K_n": kn, "C_n": cn, "alpha": marble.alpha_of(kn), "speed": four.speed,
                        "speed_error": four.speed_error, "duration": four.duration, "drop": cal.drop,
                        "positions": allg.positions, "normalized_peaks": allg.normalized_peaks}
        progress()
    law, info = marble.calibrate_compaction(UNDAMAGED_SPEED, SPEED_AFTER_FIRST, TERMINAL_SPEED, NINE_DISK_DROP)
    speeds = marble.repeated_loading(law)
    progress()
    duration = float(np.mean([g["duration"] for g in grades.values()]))
    mean_speed = float(np.mean([g.target_speed for g in GRADES.values() if g.target_speed]))
    printed = measured["rock.wavelength"]
    stated = ", ".join(f"{k} {g.target_speed:g}" for k, g in GRADES.items() if g.target_speed)
    out["rock.wavelength"] = dict(
        computed=mean_speed * marble.PULSE_DURATION,
        measure="average of the report's grade speeds (A, C, D) x the report's 75 us pulse duration at the contact",
        measure_value={"speed the printed 95 mm implies, m/s": printed / marble.PULSE_DURATION,
                       "grades (DEM, calibrated)": {k: {kk: v[kk] for kk in ("K_n", "C_n", "alpha", "speed",
                                                                              "speed_error", "duration")}
                                                    for k, v in grades.items()}},
        variants={**{f"marble {k} (1 of 3 speeds) x 75 us": g.target_speed * marble.PULSE_DURATION
                     for k, g in GRADES.items() if g.target_speed},
                  "undamaged repeated-loading chain, 1080 m/s x 75 us": UNDAMAGED_SPEED * marble.PULSE_DURATION,
                  "DEM: mean gauge speed x mean gauge pulse duration": float(
                      np.mean([g["speed"] for g in grades.values()])) * duration},
        reason=f"the printed 95 mm implies {printed / marble.PULSE_DURATION:.0f} m/s, none of the report's speeds "
               f"({stated}, undamaged {UNDAMAGED_SPEED:g}); the DEM chains' own gauge pulses last "
               f"{1e6 * duration:.0f} us (75 us triangle in), their speeds are calibration targets")
    out["rock.speed_after_first_loading"] = dict(
        computed=float(speeds[1]), status="calibration_target",
        variants={f"after {k} loadings": float(s) for k, s in enumerate(speeds) if k >= 2},
        measure="DEM marble chain, K_n after k shocks K0 (1 + a (1 - exp(-k/k_c))) (compaction), K0 and C_n fitted to "
                "1080 m/s and the nine-disk drop, a and k_c to 1400 m/s after one shock and 1450 m/s terminal; speed "
                "from the peaks at gauges on disks 1, 2, 4, 7 as in Paper I",
        measure_value={"K0, N/m": law.k0, "a": law.a, "k_c (loadings)": law.kc, "C_n, N s/m": law.damping,
                       "alpha of K0 (eq. 2.10)": marble.alpha_of(law.k0),
                       "K1/K0 against (1400/1080)^2": (info["k1"] / law.k0, (1400 / 1080) ** 2),
                       "speeds after 0..6 loadings": [float(s) for s in speeds]},
        reason=f"fitted to 1400 and 1450 m/s, so agreement is by construction; what the law predicts is the approach: "
               f"{speeds[2]:.0f} m/s after two loadings, within {abs(speeds[2] - TERMINAL_SPEED):.0f} m/s of "
               "the terminal speed the text says the speed undulates about. The later fall (micro-cracking) is not "
               "modelled: the text gives no speed for it (docs/rock.md)")
    figs["grades"] = grades
    figs["loadings"] = speeds


# the parts of the reproduction, each with the ids it computes; then the marble chains (:func:`_chains`)
PARTS = ((("rock.gauge_averaging_error",), _averaging),
         (("rock.brazilian_average_marble_C",), _brazil))
CHAINS = ("rock.wavelength", "rock.speed_after_first_loading")


def reproduce(progress=None, ids=None) -> Part:
    """The `rock.` figures (module docstring) of ``ids`` (None: every one); the part's figure data
    holds what each part that ran draws."""
    out: dict[str, dict] = {}
    figs: dict = {}
    parts = [part for names, part in PARTS if asked(ids, *names)]
    chains = asked(ids, *CHAINS)
    # the chains step once per calibrated grade, then for the compaction law
    total = len(parts) + chains * (sum(g.target_speed is not None for g in GRADES.values()) + 1)
    done = [0]

    def step():
        done[0] += 1
        if progress:
            progress(done[0], total)
    for part in parts:
        part(out, figs)
        step()
    if chains:
        _chains(out, figs, step)
        rec = gauges.read_csv(brazil.shipped(marble.EXAMPLE_RECORD))
        figs["example"] = (rec, gauges.analyse(rec))
    return Part(out, figs, figures)


def figures(figs: dict, folder) -> list[Path]:
    """Paper I Figs. 4, 5, 7, 8 and the example gauge record; Tables B-C."""
    from matplotlib.figure import Figure

    from granwave.io.figures import save as save_all

    if not figs:
        return []
    drawn = {}

    def new(*grid):
        fig = Figure(figsize=(9, 3.4) if grid else (5, 3.4), dpi=110)
        return fig, fig.subplots(*grid)

    def save(fig, name):
        fig.tight_layout()
        drawn[name] = fig

    # each figure of the parts that ran
    if "averaging" in figs:
        av = figs["averaging"]
        fig, ax = new(1, 2)
        zs, prof = av["profiles"]
        for bb, e in prof.items():
            ax[0].plot(1e3 * zs, -1e6 * e, label=f"2b = {2e3 * bb:g} mm")
        ax[0].set_xlabel("z, distance from the contact (mm)")
        ax[0].set_ylabel("-strain (microstrain)")
        ax[0].set_title("Paper I Fig. 4: gauge strain on the axis", fontsize=9)
        ax[0].legend(fontsize=7)
        for z, ls in av["lengths"].items():
            ax[1].plot(1e3 * ls, 100 * np.abs(av["curves"][z]), label=f"z = {1e3 * z:g} mm")
        ax[1].axhline(2, color="k", lw=0.5, ls=":")
        ax[1].axvline(1e3 * av["implied"], color="k", lw=0.5, ls=":")
        ax[1].set_xlabel("gauge grid length L (mm)")
        ax[1].set_ylabel("averaging error (%)")
        ax[1].set_ylim(0, 30)
        ax[1].set_title("Paper I Fig. 5", fontsize=9)
        ax[1].legend(fontsize=7)
        save(fig, "rock_gauge_strain_and_averaging.png")

    if "example" in figs:      # the marble chains ran
        rec, an = figs["example"]
        drawn |= {f"rock_example_gauges_{k}.png": f for k, f in gauges.plot(rec, an).items()}

        fig, ax = new(1, 2)
        for name, g in figs["grades"].items():
            ax[0].plot(1e3 * g["positions"], g["normalized_peaks"], "o-", ms=3,
                       label=f"marble {name} (DEM, calibrated)")
        ax[0].set_xlabel("distance from the first contact (mm)")
        ax[0].set_ylabel("normalized peak strain")
        ax[0].set_title("Paper I Fig. 7", fontsize=9)
        ax[0].legend(fontsize=7)
        s = figs["loadings"]
        ax[1].plot(np.arange(len(s)), s, "o-", label="DEM, compaction law")
        ax[1].plot([0, 1], [UNDAMAGED_SPEED, SPEED_AFTER_FIRST], "r*", ms=10, label="report")
        ax[1].axhline(TERMINAL_SPEED, color="r", lw=0.6, ls=":", label="report terminal")
        ax[1].set_xlabel("number of loadings")
        ax[1].set_ylabel("wave speed (m/s)")
        ax[1].set_title("Paper I Fig. 8 (the fall with cracking not modelled)", fontsize=9)
        ax[1].legend(fontsize=7)
        save(fig, "rock_attenuation_and_repeated_loading.png")

    if "brazil" in figs:
        ser = figs["brazil"]["series"]
        fig, ax = new(1, 2)
        for key, axis, label in (("loadings", ax[0], "number of loadings (Table B)"),
                                 ("charge", ax[1], "lead azide, mg (Table C)")):
            for disk, (x, y) in ser[key].items():
                axis.plot(x, y, "o-", label=disk)
            axis.set_xlabel(label)
            axis.set_ylabel("residual tensile strength (as printed, 'N/m^2')")
            axis.legend(fontsize=7)
        save(fig, "rock_residual_strength.png")

    return save_all(drawn, folder)
