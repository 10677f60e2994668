"""Where the report contradicts itself: each conflict computed from the report's own numbers and laws.

:func:`data_check` returns one finding per conflict (as :func:`granwave.porous.geometry.data_check` does for
Paper G's tables): the ids it decides, the statements that conflict with their places in the text
(line numbers of seed/000_ec848dc9fe08b609.txt), the arithmetic, and the numbers it gives.  A row whose
figure such a finding decides is ``disagrees: report inconsistent``, with the finding as its evidence.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from granwave import assembly as asm
from granwave.continuum import dbt
from granwave.materials import HOMALITE_100
from granwave.units import to_si

KN = 6.4e6                  # N/m, Papers B, C (line ~609)
PULSE_AT_CONTACT = 110e-6   # s, Paper E (line ~1041): "a typical duration of the pulse at the contact"
DISK_MASS = HOMALITE_100.density * np.pi * (asm.lattices.DIAMETER / 2) ** 2 * asm.lattices.THICKNESS


def sideways_drift(force: float, duration: float = PULSE_AT_CONTACT, mass: float = DISK_MASS) -> float:
    """How far an unheld disk moves under a triangular side force of peak ``force`` by the end of it: the double
    time integral of F/m, F T^2 / (4 m)."""
    return force * duration ** 2 / (4 * mass)


def junction_balance(p2_over_p1: float = 1.0, theta2: float = 30.0) -> dict:
    """Paper F's Y-junction at theta1 = 90: its momentum balance across the stem (Paper F, Fig. 10).

    Sideways the junction disk feels branch 2's reaction P2 sin(theta2), branch 1's P3, the supports' S and the
    contacts' tangential loads. P3 = 0, S = 0 and normal loading leave P2 sin(theta2) = m a: the disk drifts
    sideways by :func:`sideways_drift`, which is compared with the stem contact's compression P1 / K_n.
    """
    side = p2_over_p1 * np.sin(np.radians(theta2))
    return {"side force / P1": side, "drift / stem compression": sideways_drift(side) * KN,
            "P2/P1 assumed": p2_over_p1}


def geometry_1b_frame(p1: float = 1300.0, drop_2: float = 0.40, drop_4: float = 0.35) -> dict:
    """Geometry 1b's side disk (Paper E, Fig. 3 and line ~1043): the side force its contacts 2 (or 3) and 4 (or 5)
    put on it at the report's peak loads, which the frame, or the disk's own motion, must take."""
    a = asm.geometry_1b(2)
    x = a.positions
    p2 = p1 * (1 - drop_2)
    p4 = p2 * (1 - drop_4)
    # the right side disk (1): loads along the branch vectors from disk 0 (point 3) and disk 3 (point 5)
    u_in = (x[2] - x[0]) / np.hypot(*(x[2] - x[0]))
    u_up = (x[2] - x[3]) / np.hypot(*(x[2] - x[3]))
    side = float(p2 * u_in[0] + p4 * u_up[0])
    return {"P2 = P3, N": p2, "P4 = P5, N": p4, "outward force on a side disk, N": side,
            "its drift unheld / the compression of contact 2": sideways_drift(side) * KN / p2}


def alpha_e_readings(exponents=(6, 5, 7)) -> list[dict]:
    """Paper A's periodic-exponential set (alpha_e printed 7.3e6 lb): for each sign and power of ten of alpha_e,
    whether eq. 13 holds for both surfaces (v_b = 0.65, 0.75) and whether the more porous one is slower (Fig. 7)."""
    from granwave.report import continuum as C

    base = C.constitutive("periodic-exponential")
    x = np.linspace(C.DEPTH / 2000, C.DEPTH, 2000)
    out = []
    for sign in (1.0, -1.0):
        for e in exponents:
            c = replace(base, alpha_e=sign * to_si(7.3 * 10.0 ** e, "lbf"))
            ends = []
            for v in (0.65, 0.75):
                d = C.distribution("periodic-exponential", v_a=0.992, l=to_si(0.1, "in"), v_b=v, b=2.16 / C.INCH)
                try:
                    ends.append(float(dbt.average_speed(c, d, x)[-1]))
                except ValueError:
                    ends.append(None)
            eq13 = None not in ends
            out.append({"alpha_e, lb": sign * 7.3 * 10.0 ** e, "eq. 13 holds": eq13,
                        "porous slower": bool(eq13 and ends[0] < ends[1]), "speeds at 2 in, m/s": ends})
    return out


def chain_hybrid_errors(coefficient: float = 0.97, drop: float = 0.20, over: int = 5, contacts: int = 6) -> np.ndarray:
    """Paper D's hybrid on the single chain (C2 = ``coefficient`` per disk, line ~812) against an experiment that
    loses ``drop`` over ``over`` disk diameters (Paper E, line ~1041), at each of the first ``contacts`` contacts:
    |C^k / q^k - 1| with q = (1 - drop)^(1 / over).  Their mean is what Paper D calls its 5 % (line ~816): the two
    figures agree with each other."""
    k = np.arange(1, contacts + 1)
    return np.abs((coefficient / (1 - drop) ** (1 / over)) ** k - 1)


def contact_lengths() -> dict:
    """Paper H: the contact lengths its photographs show against the upper bound its own analysis prints."""
    r = to_si(76.2, "mm")
    lengths = {"disc-half plane, 56 us (line ~1743)": (to_si(15, "mm"), 0.007),
               "disc-disc, P wave (line ~1785)": (to_si(1.5, "mm"), 0.005),
               "disc-disc, S wave, 155 us (line ~1787)": (to_si(2, "mm"), 0.005)}
    return {k: {"a/R (a the half-length)": length / 2 / r, "printed bound": bound,
                "times the bound": length / 2 / r / bound} for k, (length, bound) in lengths.items()}


def data_check() -> list[dict]:
    """Every conflict of the report with itself that granwave computes: ``ids``, ``where``, ``what``, ``numbers``."""
    j = junction_balance()
    g = geometry_1b_frame()
    readings = alpha_e_readings()
    lengths = contact_lengths()
    worst = min(v["times the bound"] for v in lengths.values())
    return [
        dict(ids=["branch.zero_at_90", "branch.no_load_at_supports"],
             where="Paper F, line ~1235 ('fringes are symmetric in both chains, indicating predominantly normal "
                   "loading'; 'the absence of any fringe patterns at contact points along the side supports') vs "
                   "line ~1237 ('for this case [theta1 = 90, theta2 = 30] the load P3 in the 90 degree branch was "
                   "found to be zero')",
             what=f"across the stem the junction disk feels only branch 2's P2 sin 30 = {j['side force / P1']:.2f} "
                  "P2, P3, the supports and tangential loads; with the last three zero nothing balances P2, and the "
                  f"disk drifts sideways {j['drift / stem compression']:.1f} (P2/P1) x the stem contact's "
                  "compression P1/K_n within the 110 us pulse (K_n = 6.4e6 N/m): with a loaded branch 2 (Fig. 10) "
                  "one of the three statements must fail",
             numbers=j),
        dict(ids=["geom1b.no_load_at_supports"],
             where="Paper E, line ~1043 ('no fringes appear at the contacts with the supporting loading frame') vs "
                   "its loads: 1300 N at point 1, 40 % less at points 2 and 3, a further 35 % at 4 and 5",
             what=f"a side disk is pushed outward by {g['outward force on a side disk, N']:.0f} N at the peaks; "
                  f"unheld it would drift {g['its drift unheld / the compression of contact 2']:.1f} x the "
                  "compression of contact 2 within the 110 us pulse, so the frame must carry about that load",
             numbers=g),
        dict(ids=["dbt.periodic_exponential.speed_lower_when_porous"],
             where="Paper A, line ~243 (the periodic-exponential set, alpha_e = 73 x 10^5 lb, and Fig. 7: 'a slower "
                   "propagational speed for more porous media') vs eq. 13 (line ~199: Lambda_e + alpha_e/2 "
                   "(dv/dX)^2 >= 0)",
             what="neither sign of the printed alpha_e keeps eq. 13 for both surfaces and makes the more porous "
                  "one slower; only a tenfold smaller negative alpha_e (a second scan error) would: " + "; ".join(
                      f"{r['alpha_e, lb']:+.1e} lb: eq. 13 {'holds' if r['eq. 13 holds'] else 'fails'}"
                      + (f", porous {'slower' if r['porous slower'] else 'faster'}" if r["eq. 13 holds"] else "")
                      for r in readings),
             numbers=readings),
        dict(ids=["contact.disc_halfplane_a_over_R", "contact.disc_disc_a_over_R"],
             where="Paper H, line ~1717 (a/R <= 0.007 disc-half plane, <= 0.005 disc-disc, R = 76.2 mm) vs its "
                   "photographs (lines ~1743, ~1785, ~1787: contact lengths of 15, 1.5 and 2 mm)",
             what=f"the measured contact lengths are {worst:.1f} to "
                  f"{max(v['times the bound'] for v in lengths.values()):.0f} x the printed upper bounds",
             numbers=lengths)]


def finding(row_id: str, checks: list[dict] | None = None) -> dict | None:
    """The finding of :func:`data_check` that decides ``row_id``; None if none does."""
    return next((c for c in (checks if checks is not None else data_check()) if row_id in c["ids"]), None)
