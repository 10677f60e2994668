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
S2S1_TIME = 113e-6                          # frame 18 of experiment 1
S2S1_RAYS = np.radians([10.0, 20.0, 30.0])  # inside the critical angle (34.8 deg): the S circle, no head wave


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
        out["frames"] = dict(start=FRAME_DELAY, rate=FRAME_RATE, count=FRAME_COUNT, px_per_m=1000.0,
                             at=[S2S1_TIME] if experiment == 1 else [])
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


def disc_weight() -> float:
    """The disc's weight (N): the least a disc resting on the base presses with, and so the least total contact
    force that counts the contact as closed (the numerical precursor of the P front touches with far less)."""
    return HOMALITE_100.density * np.pi * (H_RADIUS ** 2 - BOREHOLE ** 2) * H_THICKNESS * 9.81


def lengths(run) -> np.ndarray:
    """The full contact length (m) over ``run.time`` (the half model's doubled), zero while the contact presses
    with less than the disc's weight (:func:`disc_weight`)."""
    c = run.contact["disc/base"]
    return np.where(2 * c["normal"] >= disc_weight(), 2 * c["length"], 0.0)


def _length_at(run, t: float) -> float:
    """The full contact length (m) at time t (:func:`lengths`)."""
    return float(lengths(run)[np.argmin(np.abs(run.time - t))])


def arrivals(experiment: int) -> dict[str, float]:
    """When the charge's fronts reach the contact (s from the charge's start), at the plate's c_p, c_s and c_R:
    P and S from the borehole wall (centre charge) or across the disc (top charge), and for a top charge the
    Rayleigh waves round the rim from the patch's edges."""
    cp, cs = HOMALITE_100.plate_wave_speeds()
    if EXPERIMENTS[experiment][1] == "centre":
        return {"P": (H_RADIUS - BOREHOLE) / cp, "S": (H_RADIUS - BOREHOLE) / cs}
    return {"P": 2 * H_RADIUS / cp, "S": 2 * H_RADIUS / cs,
            "R": (np.pi * H_RADIUS - PATCH / 2) / contact_size.rayleigh_speed(HOMALITE_100)}


def closed_intervals(run) -> list[tuple[float, float]]:
    """The spans (first, last sample, s) in which the disc presses on the base (:func:`lengths`)."""
    on = np.concatenate([[0], (lengths(run) > 0).astype(int), [0]])
    d = np.diff(on)
    return [(float(run.time[a]), float(run.time[b - 1])) for a, b in zip(np.flatnonzero(d == 1),
                                                                         np.flatnonzero(d == -1))]


def _us(x) -> float:
    return round(float(x) * 1e6, 1)


def _window(run, t: float, half: float = 0.5 / FRAME_RATE) -> tuple[float, float]:
    """The smallest and largest contact length (m) within ``half`` of t: half the camera's frame interval."""
    c = lengths(run)[np.abs(run.time - t) <= half]
    return float(c.min()), float(c.max())


def preloads() -> dict:
    """What a static load on the disc does (Hertz, plane stress, Paper E eq. 3's Delta): the disc's own weight
    and the load a 15 mm contact would need before any wave arrives."""
    from granwave.photoelastic import contact as hertz

    e = HOMALITE_100.youngs_modulus
    dl = hertz.delta(H_RADIUS, np.inf, e, 0.0, e, 0.0)
    weight = disc_weight()
    need = hertz.loads(7.5e-3, 0.0, dl, H_THICKNESS)[0]
    return {"weight, N": weight, "weight's Hertz contact length, mm": 2e3 * hertz.half_length(weight, dl, H_THICKNESS),
            "static load for a 15 mm contact, N": need,
            "its peak fringe order below the contact (0.6 p0 h / f)": 0.6 * hertz.max_pressure(7.5e-3, dl)
            * H_THICKNESS / HOMALITE_100.fringe_value}


def s2s1(run) -> dict:
    """Experiment 1's S front in the half-plane at 113 us: along rays from the contact, the farthest point where
    the rotation (which P waves lack) reaches 0.2 of its largest value (``elastodynamics.fronts.shear_front``),
    beside the depths theory gives an S front that left the contact when the P and when the S wave reached it."""
    from granwave.elastodynamics import fronts

    cs = HOMALITE_100.plate_wave_speeds()[1]
    u = run.frame_u[run.frame_index(S2S1_TIME)[0]]
    f = fronts.shear_front(run.model, u, (0.0, 0.0), S2S1_RAYS, reach=sum(HALF_PLANE), step=0.5e-3)
    a = arrivals(1)
    return {"depth": f["mean"], "per ray": f["distance"], "S2P1 theory": cs * (S2S1_TIME - a["P"]),
            "S2S1 theory": cs * (S2S1_TIME - a["S"])}


def transfer_split(run, experiment: int) -> dict[str, float]:
    """The contact impulse (N s, the whole disc's) in the windows of the P, S and (top charge) R arrivals at the
    contact (:func:`arrivals`), each up to the next arrival or the run's end (fronts after it have none)."""
    from granwave.elastodynamics import fronts

    end = float(run.time[-1])
    a = {k: v for k, v in arrivals(experiment).items() if v < end}
    names = sorted(a, key=a.get)
    edges = [a[n] for n in names] + [end]
    j = fronts.impulse_windows(run.time, 2 * run.contact["disc/base"]["normal"], edges)
    return dict(zip(names, j.tolist()))


def _simulated(out: dict, figs: dict, ids, step) -> None:
    mesh = (f"mirror half model, elements {MESH['size'] * 1e3:g} mm in the bodies and {MESH['fine'] * 1e3:g} mm "
            f"at the contact (coarse: 4.8 elements per S wavelength; benchmarks/elastodynamics.py runs 0.1 mm)")
    need = {1: asked(ids, "contact.length_exp1_56us", "contact.disc_halfplane_a_over_R",
                     "contact.s2s1_depth_exp1_113us"),
            3: asked(ids, "contact.length_exp3_84us", "contact.length_exp3_155us"),
            4: asked(ids, "contact.lost_exp4_215us", "contact.reestablished_exp4_232us",
                     "contact.little_transfer_s_wave"),
            2: asked(ids, "contact.disc_disc_a_over_R")}
    runs = {}
    for e in sorted(EXPERIMENTS):
        if need[e]:
            runs[e] = simulate(e)
            step()
    charge = {e: f"charge scaled x{a:.4g} (of 1 MPa in the borehole or 1 kN on the patch) to N_max = 30, the "
                 "paper's analysis input (its conflict: contact.disc_halfplane_a_over_R)" for e, (_, a) in runs.items()}

    def history(run):
        return {"closed (us)": [(_us(a), _us(b)) for a, b in closed_intervals(run)],
                "contact length over time, (us, mm)": [(_us(tt), round(float(x) * 1e3, 3)) for tt, x in
                                                       zip(run.time[::25], lengths(run)[::25])]}

    def length_row(e, t, key, reason, cls):
        run, _ = runs[e]
        lo, hi = _window(run, t)
        ln = lengths(run)
        out[key] = dict(computed=_length_at(run, t), status="computed",
                        measure=f"experiment {e} simulated; the contact length at {t * 1e6:g} us (the tributary "
                                f"lengths of the slave nodes pressed on the base); {charge[e]}; {mesh}",
                        measure_value={f"range within +-{0.5e6 / FRAME_RATE:g} us (mm)": (lo * 1e3, hi * 1e3),
                                       "largest (mm, at us)": (float(ln.max()) * 1e3, _us(run.time[ln.argmax()])),
                                       "fronts reach the contact (us)": {k: _us(v) for k, v in arrivals(e).items()},
                                       **history(run)},
                        reason=reason, if_disagrees=(cls, reason))
    if 1 in runs:
        run, _ = runs[1]
        bound = 2 * H_RADIUS * out["contact.disc_halfplane_a_over_R"]["computed"]
        first = closed_intervals(run)[0]
        v = {b: float(np.gradient(run.body_motion[b][:, 1], run.time)[np.argmin(np.abs(run.time - 56e-6))])
             for b in ("disc", "base")}
        pre = preloads()
        printed = measured_values()["contact.length_exp1_56us"]
        weight, b_weight = pre["weight, N"], pre["weight's Hertz contact length, mm"]
        preload = pre["static load for a 15 mm contact, N"]
        fringes = pre["its peak fringe order below the contact (0.6 p0 h / f)"]
        length_row(1, 56e-6, "contact.length_exp1_56us",
                   f"the simulated contact is the photograph's size but earlier: it closes as the P pulse arrives "
                   f"({_us(arrivals(1)['P'])} us at c_p) and grows to {1e3 * lengths(run).max():.1f} mm (eqs. 1-2 "
                   f"with the same N_max = 30: {bound * 1e3:.1f} mm; photographed {printed * 1e3:g} mm), then opens "
                   f"at {_us(first[1])} us: the pulse's push sends disc and base apart ({v['disc']:+.2f} and "
                   f"{v['base']:+.2f} m/s at 56 us), and nothing holds them. No preload does: the text has the "
                   f"contact 'established' by the wave (56 us is 'shortly after initial contact'), names no holder, "
                   f"and the disc's weight ({weight:.2f} N) makes a {b_weight:.2f} mm contact; a static 15 mm "
                   f"contact would need {preload / 1e3:.1f} kN and show {fringes:.0f} fringes before the wave. The "
                   f"photograph's contact at 56 us, {56 - _us(arrivals(1)['P']):.0f} us after the P wave's arrival, "
                   "is what the simulation does not give: the charge (the analysis input, a 5.9 us half-sine, not "
                   "the PETN's pressure history in its containment device) and the frames' time origin are not in "
                   "the text", "set-up")
        out["contact.length_exp1_56us"]["measure_value"].update(
            {"eqs. 1-2 bound of the full length at N_max = 30 (mm)": bound * 1e3,
             "centre-of-mass velocities at 56 us (m/s)": v, "static loads (Hertz)": pre})
    if 3 in runs:
        caustic = ("the paper reads the length off a pseudocaustic whose size is proportional to the contact "
                   "(its ref. 15), not equal to it; the simulated length moves in steps of one node (1 mm at "
                   "0.5 mm elements, whole model)")
        run3 = runs[3][0]
        first = closed_intervals(run3)[0]
        most = lengths(run3)[(run3.time >= first[0]) & (run3.time <= first[1])].max()
        length_row(3, 84e-6, "contact.length_exp3_84us",
                   f"{caustic}; the P pulse first closes the simulated contact from {_us(first[0])} to "
                   f"{_us(first[1])} us ({1e3 * most:.1f} mm at most; the later closings are in the measure)",
                   "measure")
        length_row(3, 155e-6, "contact.length_exp3_155us",
                   f"{caustic}; at 155 us the simulated contact opens and closes within microseconds (the range "
                   "within half a frame interval holds the photographed 2 mm), so one instant is no robust figure",
                   "measure")
    if 4 in runs:
        run, _ = runs[4]
        spans = closed_intervals(run)
        opens = next((b for a, b in spans if b >= 210e-6), None)            # last closed sample of the span at 210
        closes = next((a for a, b in spans if a > (opens or np.inf)), None)
        at = {x: _length_at(run, x * 1e-6) * 1e3 for x in (205, 210, 215, 220, 225, 232, 236)}
        lost = at[210] > 0 and opens is not None and opens < 215e-6
        again = lost and closes is not None and closes <= 232e-6
        seq = (f"simulated: closed at 210 us ({at[210]:.1f} mm), open after {_us(opens) if opens else None} us, "
               f"closed again at {_us(closes) if closes else None} us (the R fronts reach the contact at "
               f"{_us(arrivals(4)['R'])} us)")
        why = ("the sequence is the photographs' (closed as the R waves arrive, lost as their leading parts overlap, "
               "re-established by their trailing parts) but later: the charge is the analysis input (a 5.9 us "
               "half-sine scaled to N_max = 30), not the lead azide's own pulse, whose R pulse sets when its parts "
               "pass, and the text does not give the frames' time origin")
        for key, val, what in (("contact.lost_exp4_215us", lost,
                                "the contact is closed at 210 us (frame 13) and opens by 215 us (frame 14)"),
                               ("contact.reestablished_exp4_232us", again,
                                "after that opening the contact closes again by 232 us (frame 15)")):
            out[key] = dict(computed=bool(val), status="computed",
                            measure=f"experiment 4 simulated: {what}; {charge[4]}; {mesh}",
                            measure_value={"contact length at (us): mm": at, "sequence": seq, **history(run)},
                            reason=f"{seq}; {why}", if_disagrees=("set-up", why))
        split = transfer_split(run, 4)
        total = sum(split.values())
        frac = {k: v / total for k, v in split.items()}
        little = split["S"] < split["P"]
        variants = {}
        if 3 in runs:
            s3 = transfer_split(runs[3][0], 3)
            variants["experiment 3 (disc/disc, to 160 us): S share of P + S"] = s3["S"] / (s3["P"] + s3["S"])
        vy = np.gradient(run.body_motion["disc"][:, 1], run.time)
        out["contact.little_transfer_s_wave"] = dict(
            computed=bool(little), status="computed", variants=variants,
            measure="experiment 4 simulated: the contact impulse (the momentum carried across) between the P, S and "
                    "R fronts' arrivals at the contact (c_p, c_s, c_R over 2R, 2R and the rim); little during S "
                    f"when the S window's impulse is below the P window's; {charge[4]}; {mesh}",
            measure_value={"impulse per window (N s)": split, "share per window": frac,
                           "windows from (us)": {k: _us(v) for k, v in arrivals(4).items()},
                           "disc's downward centre-of-mass velocity at each window's start and at the end (m/s)":
                               {k: -float(vy[np.argmin(np.abs(run.time - x))]) for k, x in
                                (*arrivals(4).items(), ("end", run.time[-1]))}},
            reason=f"the S window carries {frac['S']:.0%} of the impulse, the P window {frac['P']:.0%}, the R window "
                   f"{frac['R']:.0%}: the top charge pushes the whole disc down (at "
                   f"{-vy[np.argmin(np.abs(run.time - 60e-6))]:.1f} m/s), and that "
                   "momentum crosses the contact as the disc is stopped (its speed at each window's start is in "
                   "the measure); the paper judged the transfer from the receptor's fringes, which show waves, not "
                   "the disc's rigid momentum",
            if_disagrees=("measure", "the paper judged the transfer qualitatively from the receptor's fringes; the "
                          "contact impulse also carries the disc's rigid momentum from the top charge"))
    if 1 in runs:
        run, _ = runs[1]
        f = s2s1(run)
        printed = measured_values()["contact.s2s1_depth_exp1_113us"]
        out["contact.s2s1_depth_exp1_113us"] = dict(
            computed=f["depth"], status="computed",
            measure="experiment 1 simulated, 113 us: the S front in the half-plane, the farthest point from the "
                    "contact where the rotation reaches 0.2 of its largest value, along rays 10, 20 and 30 degrees "
                    f"off the downward normal (elastodynamics.fronts.shear_front); {charge[1]}; {mesh}",
            measure_value={"per ray (mm)": (f["per ray"] * 1e3).round(1).tolist(),
                           "theory: S front from the contact at the P wave's arrival, c_s (t - t_P) (mm)":
                               f["S2P1 theory"] * 1e3,
                           "theory: S2S1, from the contact at the S wave's arrival, c_s (t - t_S) (mm)":
                               f["S2S1 theory"] * 1e3},
            reason=f"the simulated S front is the S2P1 wave (it left the contact as the P pulse pressed it: theory "
                   f"{f['S2P1 theory'] * 1e3:.0f} mm, simulated {f['depth'] * 1e3:.0f} mm): the borehole pressure is "
                   "rotationally symmetric and sends no S1 wave, where the paper's S1 came from the borehole's "
                   f"cracking ('a random shear wave'). The paper's S2S1 at {printed * 1e3:g} mm does not fit its own "
                   f"timing either: an S1 from the borehole reaches the contact at {_us(arrivals(1)['S'])} us and its S2S1 is "
                   f"{f['S2S1 theory'] * 1e3:.0f} mm deep at 113 us ('matches well with the theoretical predictions')",
            if_disagrees=("physics missing", "the model's borehole does not crack, so no S1 wave reaches the "
                          f"contact; the printed {printed * 1e3:g} mm is also {printed / f['S2S1 theory']:.2f} x "
                          "the S2S1 depth its own timing gives"))
    for e, key in ((1, "contact.disc_halfplane_a_over_R"), (2, "contact.disc_disc_a_over_R")):
        if e in runs and key in out:
            run, _ = runs[e]
            half = 0.5 * float(lengths(run).max())
            out[key]["measure_value"][f"simulated largest contact half-length a / R (experiment {e})"] = \
                half / H_RADIUS
    if 1 in runs and "contact.contact_time" in out:
        a, b = closed_intervals(runs[1][0])[0]
        out["contact.contact_time"]["variants"]["experiment 1 simulated: the first closing's duration"] = b - a
    figs["simulated"] = {e: r for e, (r, _) in runs.items()}


def _rows_without_simulation(out: dict) -> None:
    c_r = contact_size.rayleigh_speed(HOMALITE_100)
    out["contact.rayleigh_speed"] = dict(
        computed=c_r, status="computed",
        if_disagrees=("report inconsistent", f"the printed 110 m/s is a tenth of the Rayleigh equation's {c_r:.0f} "
                      "m/s with the paper's own Homalite: a digit lost in the scan"),
        measure="the Rayleigh equation with the plate's plane-stress c1, c2 (tests/elastodynamics: the finite "
                "elements' surface wave on a half-plane runs at it within 2 %)",
        reason="the printed 110 m/s is garbled (a digit lost); Homalite's Rayleigh speed is about 1120 m/s")


# the two-disk run the continuum set is fitted on: the report's pulse (60 us triangle, 1000 N), 250 us
CONTINUUM_MESH = {"size": 3e-3, "fine": 0.5e-3}


@lru_cache(maxsize=None)
def continuum_fit(size: float = CONTINUUM_MESH["size"], fine: float = CONTINUUM_MESH["fine"]) -> dict:
    """The DEM laws fitted to two elastic 25.4 mm Homalite disks' contact under the report's pulse
    (``elastodynamics.chain``): the linear K_n, C_n, the Hertz K, eq. 2.10's alpha, the contact duration."""
    from granwave.dem.contact_models import dynamic_stiffness
    from granwave.elastodynamics import chain

    run = chain.run_chain(n=2, t_end=250e-6, size=size, fine=fine, every=2)
    f = run.contact["disk0/disk1"]["normal"]
    d = chain.approach(run, "disk0", "disk1")
    lin, hz = chain.fit_linear(run.time, f, d), chain.fit_hertz(run.time, f, d)
    e = HOMALITE_100.youngs_modulus
    return {"linear": lin, "hertz": hz, "alpha": lin.stiffness / dynamic_stiffness(e, e, chain.THICKNESS, alpha=1.0),
            "duration": chain.contact_duration(run.time, f), "mesh": (size, fine)}


def continuum():
    """The ``continuum`` parameter set of the granular reproduction: the report's, with K_n = K_t and C_n fitted
    on the two elastic disks (:func:`continuum_fit`).  The fitted damping is ~0 (an elastic continuum loses
    nothing at a contact): C_n = max(fit, 0), Homalite's viscoelastic losses being what the continuum cannot give."""
    from dataclasses import replace

    from granwave.report.granular import REPORT

    lin = continuum_fit()["linear"]
    return replace(REPORT, normal_stiffness=lin.stiffness, tangential_stiffness=lin.stiffness,
                   normal_damping=max(lin.damping, 0.0))


def reproduce(progress=None, ids=None) -> Part:
    """The `contact.` rows of ``ids`` (None: every one): eqs. 1-2 and the simulated experiments."""
    out: dict = {}
    figs: dict = {}
    total = 1 + sum(asked(ids, *k) for k in (("contact.length_exp1_56us", "contact.disc_halfplane_a_over_R",
                                              "contact.s2s1_depth_exp1_113us"),
                                             ("contact.length_exp3_84us", "contact.length_exp3_155us"),
                                             ("contact.lost_exp4_215us", "contact.reestablished_exp4_232us",
                                              "contact.little_transfer_s_wave"),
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
    return Part(out, figs, figures, notes=[continuum_note()] if ids is None else [])


def continuum_note() -> str:
    """The continuum's DEM contact law beside the report's (the ``continuum`` set of the granular part)."""
    c = continuum_fit()
    lin, hz = c["linear"], c["hertz"]
    return (f"two elastic 25.4 mm Homalite disks under the report's 60 us, 1000 N pulse (finite elements, "
            f"{c['mesh'][0] * 1e3:g} mm elements, {c['mesh'][1] * 1e3:g} mm at the contact): the DEM's linear law "
            f"fitted to the contact force gives K_n = {lin.stiffness:.3g} N/m (eq. 2.10's alpha = {c['alpha']:.3f}; "
            f"the report: 6.4e6 N/m, alpha = 0.27) and an apparent C_n = {lin.damping:.2g} N s/m (the report: 32, "
            f"granwave's calibrated set: 3.4): an elastic continuum loses nothing at a contact, so Homalite's "
            f"viscoelastic losses, which the report's damping stands for, are what it cannot give (the continuum "
            f"set takes C_n = 0). The Hertz variant F = K delta^1.5 fits with K = {hz.stiffness:.3g} N/m^1.5 "
            f"(RMS {hz.rms:.0f} N against the linear law's {lin.rms:.0f} N, peak {lin.peak:.0f} N); contact "
            f"duration {c['duration'] * 1e6:.1f} us")


def _curves(name: str, series, xlabel: str, ylabel: str, title: str) -> tuple:
    """(file name, a figure of the (x, y, label) ``series``)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.4), dpi=110)
    ax = fig.subplots()
    for x, y, label in series:
        ax.plot(x, y, label=label)
    ax.set(xlabel=xlabel, ylabel=ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return name, fig


def figures(figs: dict, folder) -> list[Path]:
    """Paper H's a(t) bounds; each simulated experiment's contact length and its 20 camera frames (PNG, GIF)."""
    from granwave.elastodynamics import render
    from granwave.io.figures import save as save_all
    from granwave.photoelastic.camera import save_sequence

    drawn, written = {}, []
    if "bounds" in figs:
        t, curves = figs["bounds"]
        drawn.update([_curves("contact_size.png", [(1e6 * t, a, label) for label, a in curves.items()],
                              "time after the pulse reaches the contact (us)", "a(t) / R, upper bound",
                              "Paper H eqs. 1-2, the stated inputs")])
    camera = FRAME_DELAY + np.arange(FRAME_COUNT) / FRAME_RATE
    for e, run in (figs.get("simulated") or {}).items():
        fr = render.frames(run, camera, extent=(-1.2 * H_RADIUS, 1.2 * H_RADIUS, -0.6 * H_RADIUS, 2 * H_RADIUS),
                           px_per_m=1000.0, mirror=True)
        written += save_sequence(fr, Path(folder) / f"contact_exp{e}_frames")
    if figs.get("simulated"):
        drawn.update([_curves("contact_length_simulated.png",
                              [(1e6 * r.time, 1e3 * lengths(r), f"experiment {e}")
                               for e, r in figs["simulated"].items()], "time from the charge (us)",
                              "contact length (mm)", "Paper H's experiments simulated (coarse mesh)")])
    return (save_all(drawn, folder) if drawn else []) + written
