"""Paper H's dynamic contact: the `contact.` ids.

Two parts.  Eqs. 1-2's upper bounds of the contact size and the contact time
from the paper's inputs (:func:`_bounds`).  And the four photographed
experiments simulated by ``granwave.elastodynamics`` (:func:`simulate`): a disc
(R = 76.2 mm, 6.35 mm Homalite 100) on a half-plane (1, 4) or on a second disc
(2, 3), charged at its centre (1, 2: a pressure in a 3 mm borehole, granwave's
choice; the text gives no charge holder) or on its top (3, 4: a 6.35 mm patch).
The charge is the paper's own analysis input, a half-sine of length
Lambda = 12.5 mm (Lambda / c1 = 5.9 us) scaled so that the incident wave's peak
fringe order one pulse length before the contact is N_max = 30: a first,
linear, run at unit charge finds the scale.  Times are from the charge's start.
The reproduction runs the experiments at a coarse mesh (:data:`MESH`, stated in
each row); benchmarks/elastodynamics.py runs the fine one.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from granwave.materials import HOMALITE_100
from granwave.rock import contact_size
from granwave.report.reproduce import Part, asked, measured_values

# Paper H's inputs (section 3.1 and the experimental procedure)
H_C1 = 2120.0              # "Homalite 100 with c1 = 2120 m/s"
H_PULSE = 12.5e-3          # "a half sine pulse length of 12.5 mm"
H_FRINGES = 30.0           # "peak fringe order N_max = 30"
H_RADIUS = 76.2e-3         # "R1 = R2 = R = 76.2 mm"
H_THICKNESS = 6.35e-3      # "a 6.35 mm thick sheet of Homalite 100"
H_RAYLEIGH_PRINTED = 110.0
FRAME_RATE, FRAME_DELAY, FRAME_COUNT = 200e3, 25e-6, 20      # the Cranz-Schardin camera

# experiment -> (second body, charge); the paper's numbering (section 4)
EXPERIMENTS = {1: ("half-plane", "centre"), 2: ("disc", "centre"), 3: ("disc", "top"), 4: ("half-plane", "top")}
T_END = {1: 120e-6, 2: 120e-6, 3: 160e-6, 4: 240e-6}
MESH = {"size": 1.5e-3, "fine": 0.5e-3}     # reproduce's mesh: 4.8 elements per S wavelength, 8.4 per P
BOREHOLE = 3e-3
PATCH = 6.35e-3
HALF_PLANE = (200e-3, 100e-3)               # the half-plane's finite block (dashpots on its sides and bottom)


def _bounds(out: dict) -> None:
    """Paper H eqs. 1-2: the upper bounds of a/R on the half-plane and the disc, and the contact time."""
    measured = measured_values()
    rows = {}
    for name, r2 in (("halfplane", np.inf), ("disc", H_RADIUS)):
        rows[name] = contact_size.contact_bounds(H_FRINGES, H_PULSE, HOMALITE_100, H_THICKNESS, H_RADIUS, r2, c1=H_C1)
    ratio = rows["disc"]["a_over_R"] / rows["halfplane"]["a_over_R"]
    printed = {"halfplane": measured["contact.disc_halfplane_a_over_R"], "disc": measured["contact.disc_disc_a_over_R"]}
    c1p, c2p = HOMALITE_100.plate_wave_speeds()
    c_r = contact_size.rayleigh_speed(HOMALITE_100)
    c_r_h = contact_size.rayleigh_ratio(H_C1, c2p) * c2p
    rayleigh = {"c_R from E, nu, rho of Homalite 100 (plate), m/s": c_r, "c_R with Paper H's c1 = 2120 m/s": c_r_h,
                "printed c_R, m/s": H_RAYLEIGH_PRINTED, "c1, c2 of the plate, m/s": (c1p, c2p)}
    for name, key in (("halfplane", "contact.disc_halfplane_a_over_R"), ("disc", "contact.disc_disc_a_over_R")):
        r = rows[name]
        r2 = np.inf if name == "halfplane" else H_RADIUS
        u_needed = contact_size.displacement_for(printed[name], H_RADIUS, r2)
        variants = {"free edge (v_r doubled)": contact_size.contact_bounds(
            H_FRINGES, H_PULSE, HOMALITE_100, H_THICKNESS, H_RADIUS, r2, c1=H_C1, free_edge=True)["a_over_R"],
            "eq. 1 as printed (first term unsquared)": float(np.sqrt(max(
                (1 + r["u_r"] / H_RADIUS) - contact_size.eps(r["u_r"], H_RADIUS, r2) ** 2, 0.0)))}
        out[key] = dict(
            computed=r["a_over_R"], variants=variants,
            measure="Paper H eqs. 1-2 (first term squared, as the two circles' intersection gives) with the edge "
                    "displacement of the half-sine pulse under the plane-wave relation sigma_r = rho c1 v_r; peak "
                    "sigma_r = N f / (h (1 - nu)) from N = 30, f = 21.9 kN/m (Paper F), h = 6.35 mm",
            measure_value={"peak sigma_r, Pa": r["peak_stress"], "u_r, m": r["u_r"],
                           "u_r the printed bound needs, m": u_needed,
                           "fringe order the printed bound needs": H_FRINGES * u_needed / r["u_r"],
                           "disc-disc / half-plane": ratio, "printed ratio": printed["disc"] / printed["halfplane"],
                           "Rayleigh speed": rayleigh},
            reason=f"the stated inputs give an edge displacement {r['u_r'] / u_needed:.0f} x the one the printed bound "
                   f"needs (a ~ sqrt(u_r)); the text does not say how N_max = 30 became u_r, so the bound is not "
                   f"reproduced from its inputs. What eqs. 1-2 fix independently of u_r is the ratio of the two "
                   f"geometries, 1/sqrt(2) = {ratio:.3f} for small u_r, and the printed 0.005/0.007 = "
                   f"{printed['disc'] / printed['halfplane']:.3f} agrees. Printed Rayleigh speed 110 m/s is garbled: "
                   f"the Rayleigh equation gives {c_r:.0f} m/s ({c_r_h:.0f} m/s with c1 = 2120 m/s), a digit lost")
    out["contact.contact_time"] = dict(
        computed=rows["halfplane"]["contact_time"], variants={"one pulse duration Lambda / c1": H_PULSE / H_C1},
        kind="holds by construction", why="2 Lambda / c1 was chosen as the reading because it gives the printed "
        "12 us; the model itself gives no contact time",
        measure="2 Lambda / c1 with Lambda = 12.5 mm, c1 = 2120 m/s: the pulse and its reflection passing the contact",
        measure_value={"Lambda / c1, s": H_PULSE / H_C1},
        reason="a reading: with a plane half-sine pulse the edge displacement of eqs. 1-2 only grows, so the contact "
               "never opens again and the model gives no contact time; the printed 12 us is 2 Lambda / c1 to 2 %")



def _contact_curves() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Paper H's a(t) / R upper bounds under the stated inputs, on the half-plane and on a disc."""
    t = np.linspace(0, 2 * H_PULSE / H_C1, 200)
    sigma = contact_size.plane_wave_stress(H_FRINGES, HOMALITE_100.fringe_value, H_THICKNESS,
                                           HOMALITE_100.poisson_ratio)
    u = contact_size.edge_displacement(t, sigma, H_PULSE, HOMALITE_100.density, H_C1)
    return t, {label: contact_size.half_length(u, H_RADIUS, r2) / H_RADIUS
               for label, r2 in (("disc on half-plane", np.inf), ("disc on disc", H_RADIUS))}


def spec(experiment: int, amplitude: float = 1.0, size: float = MESH["size"], fine: float = MESH["fine"],
         t_end: float | None = None, frames: bool = True) -> dict:
    """The scenario (``granwave.elastodynamics.scenario``) of one of Paper H's experiments; ``amplitude`` scales
    the charge (1: 1 MPa in the borehole, or 1 kN on the patch)."""
    other, charge = EXPERIMENTS[experiment]
    disc = dict(name="disc", shape="disk", centre=[0.0, H_RADIUS], radius=H_RADIUS, thickness=H_THICKNESS,
                size=size, fine=fine, hole_radius=BOREHOLE if charge == "centre" else 0.0)
    if other == "disc":
        second = dict(name="base", shape="disk", centre=[0.0, -H_RADIUS], radius=H_RADIUS, thickness=H_THICKNESS,
                      size=size, fine=fine)
    else:
        w, h = HALF_PLANE
        second = dict(name="base", shape="half-plane", corner=[-w / 2, -h], width=w, height=h,
                      thickness=H_THICKNESS, size=size, fine=fine)
    if charge == "centre":
        ch = dict(body="disc", kind="borehole", pressure=1e6 * amplitude)
    else:
        ch = dict(body="disc", kind="patch", at=[0.0, 2 * H_RADIUS], width=PATCH, force=1e3 * amplitude)
    ch.update(pulse="half-sine", duration=H_PULSE / H_C1)
    out = {"bodies": [disc, second], "charge": ch,
           "contact": [dict(slave="disc", master="base", reach=0.25 * H_RADIUS)],
           "probes": [dict(at=[0.0, H_PULSE])],
           "run": dict(t_end=T_END[experiment] if t_end is None else t_end, mirror=True,
                       min_elements_per_wavelength=4)}
    if frames:
        out["frames"] = dict(start=FRAME_DELAY, rate=FRAME_RATE, count=FRAME_COUNT, px_per_m=1000.0)
    return out


def _peak_fringe(run) -> float:
    s = run.probe_stress[:, 0]
    return float(np.max(np.hypot(s[:, 0] - s[:, 1], 2 * s[:, 2])) * H_THICKNESS / HOMALITE_100.fringe_value)


@lru_cache(maxsize=None)
def charge_scale(charge: str, size: float = MESH["size"], fine: float = MESH["fine"]) -> float:
    """The charge amplitude that gives N_max = 30 one pulse length before the contact: a linear run of the charged
    disc alone at unit charge, stopped once the incident pulse has passed that point (before it, the second body
    plays no part, so experiments 1, 2 and 3, 4 share it)."""
    from granwave.elastodynamics import scenario

    e = next(k for k, (_, c) in EXPERIMENTS.items() if c == charge)
    travel = (H_RADIUS if charge == "centre" else 2 * H_RADIUS) - H_PULSE
    sp = spec(e, 1.0, size, fine, t_end=travel / H_C1 + 2.5 * H_PULSE / H_C1, frames=False)
    sp["bodies"], sp["contact"] = sp["bodies"][:1], []
    return H_FRINGES / _peak_fringe(scenario.run(scenario.build(sp)))


@lru_cache(maxsize=None)
def simulate(experiment: int, size: float = MESH["size"], fine: float = MESH["fine"]):
    """(run, charge amplitude) of an experiment with its charge scaled to N_max = 30 (:func:`charge_scale`)."""
    from granwave.elastodynamics import scenario

    amplitude = charge_scale(EXPERIMENTS[experiment][1], size, fine)
    return scenario.run(scenario.build(spec(experiment, amplitude, size, fine))), amplitude


def _length_at(run, t: float) -> float:
    """The full contact length (m) at time t (the half model's, doubled)."""
    c = run.contact["disc/base"]["length"]
    return float(2 * c[np.argmin(np.abs(run.time - t))])


def _simulated(out: dict, figs: dict, ids, step) -> None:
    mesh = (f"mirror half model, elements {MESH['size'] * 1e3:g} mm in the bodies and {MESH['fine'] * 1e3:g} mm "
            f"at the contact (coarse: 4.8 elements per S wavelength; benchmarks/elastodynamics.py runs 0.1 mm)")
    need = {1: asked(ids, "contact.length_exp1_56us", "contact.disc_halfplane_a_over_R"),
            3: asked(ids, "contact.length_exp3_84us", "contact.length_exp3_155us"),
            4: asked(ids, "contact.lost_exp4_215us", "contact.reestablished_exp4_232us"),
            2: asked(ids, "contact.disc_disc_a_over_R")}
    runs = {}
    for e in sorted(EXPERIMENTS):
        if need[e]:
            runs[e] = simulate(e)
            step()
    inconsistent = ("the inputs conflict: N_max = 30 in a plane wave means sigma_r = N f / (h (1 - nu)) = "
                    f"{H_FRINGES * HOMALITE_100.fringe_value / (H_THICKNESS * (1 - HOMALITE_100.poisson_ratio)) / 1e6:.0f} "
                    "MPa, above Homalite 100's strength, and eqs. 1-2 with it give a bound far above the printed "
                    "a/R (contact.disc_halfplane_a_over_R's reason)")
    charge = {e: f"charge scaled x{a:.4g} (of 1 MPa in the borehole or 1 kN on the patch) to N_max = 30"
              for e, (_, a) in runs.items()}

    def length_row(e, t, key):
        run, _ = runs[e]
        out[key] = dict(computed=_length_at(run, t), status="computed",
                        measure=f"experiment {e} simulated; the contact length at {t * 1e6:g} us (the span of the "
                                f"nodes in contact); {charge[e]}; {mesh}",
                        measure_value={"contact length over time, (us, mm)":
                                       [(round(float(tt) * 1e6, 1), round(float(2 * a) * 1e3, 3)) for tt, a in
                                        zip(run.time[::25], run.contact["disc/base"]["length"][::25])]},
                        reason=f"Paper H read its length off a pseudocaustic. {inconsistent}")
    if 1 in runs:
        length_row(1, 56e-6, "contact.length_exp1_56us")
    if 3 in runs:
        length_row(3, 84e-6, "contact.length_exp3_84us")
        length_row(3, 155e-6, "contact.length_exp3_155us")
    if 4 in runs:
        run, _ = runs[4]
        ln = 2 * run.contact["disc/base"]["length"]
        t = run.time
        before = ln[(t > 100e-6) & (t < 205e-6)].max(initial=0.0) > 0
        lost = before and _length_at(run, 215e-6) == 0
        again = lost and _length_at(run, 232e-6) > 0
        for key, val, what in (("contact.lost_exp4_215us", lost, "no node in contact at 215 us after contact before"),
                               ("contact.reestablished_exp4_232us", again, "nodes in contact again at 232 us")):
            out[key] = dict(computed=bool(val), status="computed",
                            measure=f"experiment 4 simulated: {what}; {charge[4]}; {mesh}",
                            measure_value={"contact length at 205, 215, 225, 232 us (mm)":
                                           [_length_at(run, x) * 1e3 for x in (205e-6, 215e-6, 225e-6, 232e-6)]},
                            reason="without gravity or a preload the disc rests on the base with no force: once a "
                                   "wave separates them, only a later compression brings the contact back")
    for e, key in ((1, "contact.disc_halfplane_a_over_R"), (2, "contact.disc_disc_a_over_R")):
        if e in runs and key in out:
            run, _ = runs[e]
            half = float(run.contact["disc/base"]["length"].max())
            out[key]["measure_value"]["simulated largest contact half-length a / R (experiment %d)" % e] = half / H_RADIUS
    figs["simulated"] = {e: r for e, (r, _) in runs.items()}


def _rows_without_simulation(out: dict) -> None:
    c_r = contact_size.rayleigh_speed(HOMALITE_100)
    out["contact.rayleigh_speed"] = dict(
        computed=c_r, status="computed", kind="disagrees: report inconsistent",
        why=f"the printed 110 m/s is a tenth of the Rayleigh equation's {c_r:.0f} m/s: a digit lost in the scan",
        measure="the Rayleigh equation with the plate's plane-stress c1, c2 (tests/elastodynamics: the finite "
                "elements' surface wave on a half-plane runs at it within 2 %)",
        reason="the printed 110 m/s is garbled (a digit lost); Homalite's Rayleigh speed is about 1120 m/s")
    out["contact.s2s1_depth_exp1_113us"] = dict(
        computed=None, status="not_reproduced",
        reason="the S2S1 front is a fringe feature of the photograph; reading it off the simulated frames needs a "
               "front tracker on the fringe field, not written yet")
    out["contact.little_transfer_s_wave"] = dict(
        computed=None, status="not_reproduced",
        reason="the energy and momentum carried across the contact by each wave is not yet split out of the "
               "simulated contact force history")


def reproduce(progress=None, ids=None) -> Part:
    """The `contact.` rows of ``ids`` (None: every one): eqs. 1-2 and the simulated experiments."""
    out: dict = {}
    figs: dict = {}
    total = 1 + sum(asked(ids, *k) for k in (("contact.length_exp1_56us", "contact.disc_halfplane_a_over_R"),
                                             ("contact.length_exp3_84us", "contact.length_exp3_155us"),
                                             ("contact.lost_exp4_215us", "contact.reestablished_exp4_232us"),
                                             ("contact.disc_disc_a_over_R",)))
    done = [0]

    def step():
        done[0] += 1
        if progress:
            progress(done[0], total)
    _bounds(out)
    figs["bounds"] = _contact_curves()
    _rows_without_simulation(out)
    step()
    _simulated(out, figs, ids, step)
    return Part(out, figs, figures)


def figures(figs: dict, folder) -> list[Path]:
    """Paper H's a(t) bounds; each simulated experiment's contact length and its 20 camera frames (PNG, GIF)."""
    from matplotlib.figure import Figure

    from granwave.elastodynamics import render
    from granwave.io.figures import save as save_all
    from granwave.photoelastic.camera import save_sequence

    if not figs:
        return []
    drawn = {}

    def new(*grid):
        fig = Figure(figsize=(9, 3.4) if grid else (5, 3.4), dpi=110)
        return fig, fig.subplots(*grid)

    def save(fig, name):
        fig.tight_layout()
        drawn[name] = fig


    if "bounds" in figs:
        t, curves = figs["bounds"]
        fig, ax = new()
        for label, a in curves.items():
            ax.plot(1e6 * t, a, label=label)
        ax.set_xlabel("time after the pulse reaches the contact (us)")
        ax.set_ylabel("a(t) / R, upper bound")
        ax.set_title("Paper H eqs. 1-2, the stated inputs", fontsize=9)
        ax.legend(fontsize=7)
        save(fig, "contact_size.png")
    written = []
    if figs.get("simulated"):
        fig, ax = new()
        for e, run in figs["simulated"].items():
            ax.plot(1e6 * run.time, 2e3 * run.contact["disc/base"]["length"], label=f"experiment {e}")
        ax.set_xlabel("time from the charge (us)")
        ax.set_ylabel("contact length (mm)")
        ax.set_title("Paper H's experiments simulated (coarse mesh)", fontsize=9)
        ax.legend(fontsize=7)
        save(fig, "contact_length_simulated.png")
        for e, run in figs["simulated"].items():
            fr = render.frames(run, run.frame_times, extent=(-1.2 * H_RADIUS, 1.2 * H_RADIUS, -0.6 * H_RADIUS,
                                                              2 * H_RADIUS), px_per_m=1000.0, mirror=True)
            written += save_sequence(fr, Path(folder) / f"contact_exp{e}_frames")
    return save_all(drawn, folder) + written
