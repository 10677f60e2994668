"""The granular figures of the report (Papers B-F) computed with one calibrated parameter set."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwave.analysis import calibration as C
from granwave.analysis import experiments as E
from granwave.dem import dynamic_stiffness
from granwave.materials import HOMALITE_100

SIDE_PUSH = ("the DEM junction disk is pushed sideways by the reaction of the inclined branch, which loads the "
             "branch on the other side; the experiments' side supports, which the text does not describe, may "
             "hold the junction")
MISSING = ("the measured per-contact loads are drawn in the report's figures, which the text does not hold; "
           "granwave's per-contact DEM peaks are in the figures of this report")
BRANCH_ANGLES = (30, 45, 60, 75, 90)


def reproduce(progress=None) -> dict[str, dict]:
    """Every `chain.`, `geom1b.`, `bcc.`, `hcp.`, `hhcp.`, `branch.`, `voids.`, `inclusion.` figure and
    `homalite.dynamic_stiffness`, with the parameters calibrated on the chain (speed 1000 m/s, 20 % drop over 5D)."""
    steps = 9
    done = [0]

    def tick():
        done[0] += 1
        if progress:
            progress(done[0], steps)

    out: dict[str, dict] = {}
    e = HOMALITE_100.youngs_modulus
    out["homalite.dynamic_stiffness"] = dict(computed=dynamic_stiffness(e, e, 6.35e-3, 0.27),
                                             measure="eq. 2.10 with alpha = 0.27, E = 4.8 GPa, h = 6.35 mm")
    cal = C.calibrate(1000.0, 0.20)
    p = cal.parameters
    cal_note = (f"calibrated on the chain: Kn = {p.normal_stiffness:.4g} N/m, Cn = {p.normal_damping:.3g} N s/m "
                f"(report: 6.4e6, 32); Kt = Kn, friction 0.5; triangular 60 us pulse, dt 2 us")
    tick()

    res, chain = E.chain_run(p)
    m = E.chain_measures(res, chain)
    out["chain.wave_speed_steady"] = dict(computed=m["speed"], measure="least-squares speed of the peak arrival "
                                          "down the chain (a calibration target)", reason=cal_note)
    out["chain.wave_speed_initial"] = dict(
        computed=m["initial_speed"], measure="speed over the first four inches",
        reason="a linear contact law has one stiffness, so the first disks are not faster; a Hertzian law may be")
    out["chain.pulse_duration"] = dict(computed=m["pulse_duration"], measure="time above 5 % of the peak at the "
                                       "middle contact",
                                       reason="the DEM input is the report's 60 us triangle; the explosive's own "
                                              "pulse is not known, and dispersion spreads it down the chain")
    out["chain.wavelength"] = dict(computed=m["wavelength"], measure="chain speed x pulse duration")
    out["chain.peak_drop_5D"] = dict(computed=m["drop_5D"], measure="1 - P(6,7)/P(1,2) (a calibration target)")
    out["chain.transfer_coefficient"] = dict(computed=m["transfer_coefficient"],
                                             measure="geometric mean of P(n+1)/P(n) down the chain")
    out["chain.dem_calibration_speed"] = dict(computed=m["speed"], measure="DEM chain speed with the calibrated set")
    tick()

    g = E.geometry_1b_measures(p)
    reading = "geometry 1b read as a column of rhombic four-disk cells (see granwave.assembly.geometry_1b)"
    out["geom1b.wave_speed_vertical"] = dict(computed=g["speed_vertical"], measure="half-peak first-arrival front, "
                                             "vertical",
                                             reason=reading + "; in it the front runs straight down the W-X contacts "
                                             "between cells, so the reading itself may be what differs")
    out["geom1b.peak_contact_1"] = dict(computed=None, reason="the charge is not known, so the input is scaled "
                                        "to make contact 1 carry the measured 1300 N: it sets the scale of the "
                                        "other geometry-1b figures and cannot be predicted")
    out["geom1b.peak_contact_6"] = dict(computed=g["peak_6"], measure="peak at point 6 with point 1 at 1300 N")
    out["geom1b.drop_1_to_6"] = dict(computed=g["drop_1_to_6"], measure="1 - P6/P1")
    tick()

    s = E.square_column(p)
    out["bcc.single_column_only"] = dict(computed=bool(s["off_column_ratio"] < 0.05),
                                         measure="largest off-column peak / largest column peak (< 0.05)",
                                         measure_value=s["off_column_ratio"])
    pre = E.square_prestress(p)
    out["bcc.prestress_speedup"] = dict(
        computed=pre["speedup"], measure=f"speed down the column below a centre charge: {pre['free']:.0f} m/s free, "
        f"{pre['prestressed']:.0f} m/s under 250 N biaxial prestress",
        reason="the speed-up comes from the no-tension contacts: unloaded, the lattice opens behind the pulse; "
               "prestressed, every contact stays closed and the chain responds linearly")
    tick()

    h = E.hcp_measures(E.hcp_run(p), p)
    out["hcp.wave_speed_vertical"] = dict(computed=h["speed_vertical"], measure="half-peak first-arrival front, "
                                          "vertical")
    out["hcp.wave_speed_leading_front"] = dict(computed=h["speed_leading_front"],
                                               measure="half-peak arrival along the two primary chains",
                                               reason="the front of a dispersing pulse runs ahead of its peak; "
                                                      "the peak itself travels at about 1010 m/s (granwave demo)")
    out["hcp.primary_chain_drop_5D"] = dict(computed=h["primary_drop_5D"], measure="1 - P6/P1 along the primary "
                                            "chains from the charge")
    out["hcp.transfer_C1"] = dict(computed=h["C1"], measure="DEM peak at the 60-degree contacts / entry peak, "
                                  "disks 2-4 of a primary chain")
    out["hcp.transfer_C2"] = dict(computed=h["C2"], measure="DEM peak straight on / entry peak, same disks")
    out["hcp.primary_tangential_small"] = dict(
        computed=bool(h["primary_tangential_ratio"] < 0.1), measure="max |Ft| / max Fn on the primary chains (< 0.1)",
        measure_value=h["primary_tangential_ratio"],
        note_if_false="with Kt = Kn and free rotation the primary-chain contacts carry tangential load in the DEM; "
                      "the report's own DEM had the tangential force switched off")
    out["hcp.no_transfer_acute"] = dict(
        computed=bool(h["acute_ratio"] < 0.1), measure="largest peak across disk A's contacts that point backwards "
        "(branch angle > 90) / its entry peak (< 0.1)", measure_value=h["acute_ratio"],
        note_if_false="the backward contacts of disk A are loaded by its other neighbours (superposition), "
                      "not by transfer through A")
    out["hcp.intense_region_between_primary_chains"] = dict(
        computed=bool(h["inside_outside_ratio"] > 1.3), measure="mean peak inside / outside the triangle bounded by "
        "the primary chains, chains excluded (> 1.3)", measure_value=h["inside_outside_ratio"],
        note_if_false="the DEM spreads more load outside the primary chains than the photographs show")
    out["hcp.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
    tick()

    hh = E.hhcp_measures(p)
    reading = "geometry 1e read as rows stacked alternately hexagonally and square (see granwave.assembly.hhcp)"
    out["hhcp.wave_speed_vertical"] = dict(computed=hh["speed_vertical"], measure="half-peak first-arrival front, "
                                           "vertical",
                                           reason=reading)
    out["hhcp.wave_speed_horizontal"] = dict(computed=hh["speed_horizontal"],
                                             measure="half-peak arrival along the most loaded upper row, outward "
                                             "from the centre",
                                             reason=reading)
    tick()

    grid = {(t1, t2): E.branch_measures(p, t1, t2) for t1 in BRANCH_ANGLES for t2 in BRANCH_ANGLES if t1 + t2 >= 60}
    falls = []
    for t1 in BRANCH_ANGLES:
        r = [grid[(t1, t2)]["P2/P1"] for t2 in BRANCH_ANGLES if (t1, t2) in grid]
        falls.append(bool(np.all(np.diff(r) < 0)))
    out["branch.transfer_falls_with_angle"] = dict(
        computed=bool(all(falls)), note_if_false=SIDE_PUSH,
        measure="P2/P1 strictly falls as theta2 goes 30..90, for every theta1 30..90",
        measure_value={str(t1): [round(grid[(t1, t2)]["P2/P1"], 3) for t2 in BRANCH_ANGLES if (t1, t2) in grid]
                       for t1 in BRANCH_ANGLES})
    z = grid[(90, 30)]["P3/P1"]
    out["branch.zero_at_90"] = dict(computed=bool(z < 0.05), measure="P3/P1 for theta1 = 90, theta2 = 30 (< 0.05)",
                                    measure_value=z, note_if_false=SIDE_PUSH)
    rises = []
    for t2 in BRANCH_ANGLES:
        r = [grid[(t1, t2)]["P2/P1"] for t1 in BRANCH_ANGLES if (t1, t2) in grid]
        rises.append(bool(np.all(np.diff(r) >= 0)))
    out["branch.higher_theta1_less_attenuation"] = dict(
        computed=bool(all(rises)), measure="for each theta2, P2/P1 does not fall as theta1 rises 30..90",
        measure_value=[bool(x) for x in rises], note_if_false=SIDE_PUSH)
    d15 = E.branch_measures(p, 60, 15)["duration_2"]
    d75 = grid[(60, 75)]["duration_2"]
    out["branch.duration_ratio_15_to_75"] = dict(computed=d75 / d15, measure="contact-load duration on branch 2, "
                                                 "theta2 = 75 vs 15, theta1 = 60")
    tick()

    dm = E.defect_measures(p)
    out["voids.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
    out["inclusion.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
    up = dm["inclusion"]["upper"] / dm["intact"]["upper"]
    lo = dm["inclusion"]["lower"] / dm["intact"]["lower"]
    out["inclusion.blocks_column"] = dict(
        computed=bool(up > 1.2 and lo < 1.0), measure="steel disk on the centreline, row 3: its upper contacts' peaks "
        "vs the intact block (> 1.2: reflection) and its lower contacts' (< 1: little transmitted)",
        measure_value=[up, lo])
    out["inclusion.attenuates_more_than_void"] = dict(
        computed=bool(dm["inclusion"]["below"] < dm["void"]["below"]),
        measure="summed peaks at the upper contacts of the next centreline disk below the defect (path A-B), "
        "inclusion vs void, N", measure_value=[dm["inclusion"]["below"], dm["void"]["below"]])
    tick()
    out["_figures"] = dict(calibration=cal, parameters=p, branch_grid=grid)
    tick()
    return out


def figures(extras: dict, folder: Path) -> list[Path]:
    """The granular figures of the reproduction: calibration, chain histories, HCP peaks, branch curves."""
    from granwave.analysis import figures as F
    from granwave.io.results import plot_histories

    folder.mkdir(parents=True, exist_ok=True)
    info = extras["_figures"]
    p = info["parameters"]
    paths = [folder / "calibration.png"]
    C.plot(info["calibration"], paths[0])
    res, chain = E.chain_run(p)
    paths.append(folder / "chain_contact_loads.png")
    plot_histories(res, paths[-1], pairs=list(zip(chain[:6], chain[1:7])))
    hcp = E.hcp_run(p)
    paths.append(F.peaks_on_assembly(hcp, folder / "hcp_peaks.png", p.peak, title="HCP: peak load / input (DEM)"))
    for name, a in (("void", None), ("inclusion", None)):
        from granwave import assembly as asm
        base = asm.hcp(10, 11)
        t = asm.centreline(base, below=1, count=1)
        a = asm.with_voids(base, t) if name == "void" else asm.with_inclusions(base, t)
        paths.append(F.peaks_on_assembly(E.hcp_run(p, a), folder / f"hcp_{name}_peaks.png", p.peak,
                                         title=f"HCP with a centreline {name}: peak load / input (DEM)"))
    paths.append(F.branch_curves(info["branch_grid"], folder / "branch_angle.png"))
    return paths
