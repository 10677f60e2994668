"""LAMMPS interop: a scenario as a LAMMPS GRANULAR deck, and LAMMPS dumps back into granwave's results.

``export(scenario, out)`` writes ``in.granwave`` (the deck), ``data.granwave``
(the disks) and ``granwave.json`` (what the import needs: the assembly, the
pulses, the ids, the time step).

The disk-disk law is written in one of two pair styles (``pair_style_of``):

* ``gran/hooke/history`` wherever it says granwave's law exactly: the linear
  law with one set of constants for every disk pair and, when there is a
  dashpot, one disk mass (LAMMPS damps with m_eff gamma, so gamma = C / m_eff).
  It applies the tangential force's torque at the full radius, as granwave does.
* ``pair_style granular`` otherwise (the Hertz law, several materials, unequal
  masses with dashpots), with granwave's constants per type pair
  (``ContactLaw.pair_table``, so eq. 2.10 and E*, G* agree), ``damping
  velocity`` (the dashpot C_n in N s/m, not scaled by the mass) and
  ``limit_damping`` (no tension); the linear law is ``hooke`` +
  ``linear_history``, the Hertz law ``hertz`` + ``mindlin/force`` (incremental
  Mindlin stiffness 8 G* a, as granwave integrates it); each sub-model of
  ``dem/contact_models.py`` writes its own words (``hertz/material E damp nu``,
  ``damping mass_velocity``/``viscoelastic``, and Tsuji's force through
  ``damping coeff_restitution``, whose prefactor LAMMPS versions share while
  ``tsuji``'s gained a sqrt(2) after 22 Jul 2025).  With a damping that scales
  with m*, held disks get ``fix freeze`` so that LAMMPS, like granwave, counts
  them infinitely heavy.  pair granular applies
  the tangential force's torque at R - delta/2, not R: with tangential springs
  on, its spins, and through them the forces, differ from granwave's by
  O(delta / 2R) (docs/lammps.md gives the measured sizes).

Walls are ``fix wall/gran granular`` (full-radius torque) with each wall pair's
constants.  Disks of one material, radius and thickness share an atom type,
whose mass is set to rho pi R^2 h; ``fix nve/sphere disc`` gives I = m R^2 / 2.

``read(folder)`` turns ``contacts.dump`` (every contact's normal and
tangential force, ``compute pair/local``) and ``disks.dump`` into a
``SimulationResult``.  docs/lammps.md lists what is refused and why.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from granwave.dem import kernels as K
from granwave.io import scenario as scn
from granwave.files import atomic_write

DECK, DATA, META = "in.granwave", "data.granwave", "granwave.json"
CONTACT_DUMP, DISK_DUMP = "contacts.dump", "disks.dump"
NO_LIMIT = 1e30            # a friction coefficient that never limits (granwave's "friction = None")
CLASSIC_MU_MAX = 1e4       # the largest friction coefficient gran/hooke/history accepts
META_FORMAT = 1


def _g(x) -> str:
    """A number as LAMMPS reads it back exactly."""
    return repr(float(x))


class LammpsError(ValueError):
    """A scenario that has no LAMMPS equivalent, or a folder that is not an exported, run deck."""


def refusals(sc: scn.Scenario, sim) -> list[str]:
    """What in this scenario the deck cannot say, each with the field and what to do."""
    c = sc.contact
    out = []
    if c.cohesion and c.friction is not None:
        out.append("contact.cohesion: LAMMPS's linear_history/mindlin limit is mu*F_n, with no constant c "
                   "(its cohesive models are JKR/DMT adhesion, another law); set cohesion = 0")
    if c.global_damping:
        out.append("contact.global_damping: granwave damps spin with C_g R^2 per disk; fix viscous damps "
                   "translation only; set global_damping = 0 (or use local dashpots)")
    law = sim.contact
    if c.tangential_damping and law.damping_model.mass_dependent:
        out.append(f"contact.tangential_damping: LAMMPS scales its tangential dashpot with the normal one's "
                   f"prefactor, which damping {law.damping!r} does not keep constant; set tangential_damping = 0")
    elif c.tangential_damping and not c.normal_damping:
        out.append("contact.tangential_damping: LAMMPS sets the tangential dashpot as a multiple of the normal "
                   "one (x_gamma_t); give normal_damping > 0 or tangential_damping = 0")
    if sc.run.settle:
        out.append("run.settle: the prestress settle (critical global damping, then a clock reset) has no "
                   "deck equivalent; settle in LAMMPS yourself, or set settle = false")
    for k, ld in enumerate(sc.load):
        if ld.shape == "table":
            out.append(f"load.{k}.shape = 'table': tabulated pulses are not exported; use 'triangular' or "
                       "'half-sine'")
    for w, (a, b) in enumerate(zip(sim.wall_a, sim.wall_b)):
        axis = _wall_axis(a, b)
        if axis is None:
            out.append(f"wall {w} (from {a.tolist()} to {b.tolist()} m): fix wall/gran has planes, not segments; "
                       "only walls along x or y are exported")
            continue
        along = 1 - axis
        lo, hi = sorted((a[along], b[along]))
        reach = sim.pos[:, along]
        if np.any(reach < lo) or np.any(reach > hi):
            out.append(f"wall {w}: some disks lie beyond its ends, where a LAMMPS plane would still touch them; "
                       "make the wall span the assembly")
    return out


def _wall_axis(a, b):
    """0 for a wall at constant x (an xplane), 1 at constant y, None if it is slanted."""
    d = np.abs(np.asarray(b, float) - np.asarray(a, float))
    if d[0] <= 1e-12 * d.max():
        return 0
    if d[1] <= 1e-12 * d.max():
        return 1
    return None


def _law_words(law, p: np.ndarray) -> str:
    """pair_coeff / wall/gran words of a ``ContactLaw`` for one material pair's constants (its pair table row),
    each sub-model writing its own."""
    normal, damping, tangential = law.models
    damp, damping_words = damping.lammps(p, normal)
    cn, ct = p[K.P_CN], p[K.P_CT]
    xgt = ct / cn if cn > 0 else 0.0     # refusals() keeps C_t to the velocity dashpot, where C = C_n
    return (f"{normal.lammps(p, damp)} {tangential.lammps(p, xgt, min(p[K.P_MU], NO_LIMIT))} {damping_words} "
            "limit_damping")


def pair_style_of(sim, classes=None) -> tuple[str, str | None]:
    """("gran/hooke/history", its pair_style line) where that style says granwave's law exactly, else
    ("granular", None).

    ``gran/hooke/history`` has one set of constants and damps with m_eff gamma_n v_n (m_eff = m_i m_j /
    (m_i + m_j)); granwave's dashpot is a constant C_n.  So: the linear law, the same K_n, K_t, C_n, C_t
    and mu for every pair of the disks' materials, and, when C_n or C_t is not zero, one disk mass.  A
    friction coefficient above 1e4 (or none) is written as 1e4, the largest the style accepts: a contact
    slips there only when F_t > 1e4 F_n, in the last fraction of a step before it opens.
    """
    a = sim.assembly
    if classes is None:
        classes = sorted(set(zip(a.material.tolist(), a.radii.tolist(), a.thickness.tolist())))
    if sim.law != K.LAW_LINEAR:
        return "granular", None
    mats = sorted({c[0] for c in classes})
    cols = [K.P_KN, K.P_KT, K.P_CN, K.P_CT, K.P_MU]
    rows = {tuple(sim.pair_params[mi, mj, cols].tolist()) for mi in mats for mj in mats}
    if len(rows) != 1:
        return "granular", None
    kn, kt, cn, ct, mu = rows.pop()
    mass = a.masses()
    masses = sorted(set(mass.tolist()))
    if (cn or ct) and len(masses) != 1:
        return "granular", None
    if ct and not kt:
        return "granular", None           # LAMMPS's slip rescale divides by K_t
    meff = masses[0] / 2.0
    return "gran/hooke/history", (f"pair_style gran/hooke/history {_g(kn)} {_g(kt)} {_g(cn / meff)} "
                                  f"{_g(ct / meff)} {_g(min(mu, CLASSIC_MU_MAX))} 1 limit_damping")


def _pulse_expr(ld) -> str:
    """The pulse amplitude as a LAMMPS equal-style formula of the elapsed time."""
    t0, d = ld.start, ld.duration
    s = f"(time-{_g(t0)})"
    inside = f"({s}>0)*({s}<{_g(d)})"
    if ld.shape == "half-sine":
        return f"{_g(ld.peak)}*{inside}*sin(PI*{s}/{_g(d)})"
    r = d / 2 if ld.rise is None else ld.rise
    return f"{_g(ld.peak)}*{inside}*(({s}<{_g(r)})*{s}/{_g(r)}+({s}>={_g(r)})*({_g(d)}-{s})/{_g(d - r)})"


def export(scenario: str | Path, out: str | Path) -> dict:
    """Write the deck, the data file and granwave.json for a scenario; refuse what LAMMPS cannot run."""
    sc, base = scn.load(scenario)
    sim = scn.build_simulation(sc, base)
    bad = refusals(sc, sim)
    if bad:
        raise LammpsError(f"{scenario}: no LAMMPS equivalent for " + "; ".join(bad))
    a = sim.assembly
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    steps = scn.n_steps(sim, sc)
    # atom types: one per (material, radius, thickness)
    keys = list(zip(a.material.tolist(), a.radii.tolist(), a.thickness.tolist()))
    classes = sorted(set(keys))
    atype = np.array([classes.index(k) + 1 for k in keys])
    mass = a.masses()
    span = np.ptp(a.positions, axis=0).max() + 4 * a.radii.max()
    lo, hi = a.positions.min(axis=0) - span, a.positions.max(axis=0) + span
    lines = ["granwave export: LAMMPS data file (units si, atom_style sphere)", "",
             f"{a.n} atoms", f"{len(classes)} atom types", "",
             f"{_g(lo[0])} {_g(hi[0])} xlo xhi", f"{_g(lo[1])} {_g(hi[1])} ylo yhi", "-0.5 0.5 zlo zhi", "",
             "Atoms # sphere", ""]
    for k in range(a.n):
        r = a.radii[k]
        lines.append(f"{k + 1} {atype[k]} {_g(2 * r)} {_g(mass[k] / (np.pi * r * r))} "
                     f"{_g(a.positions[k, 0])} {_g(a.positions[k, 1])} 0.0")
    atomic_write(out / DATA, lambda p: p.write_text("\n".join(lines) + "\n"))

    lid = {int(i): k + 1 for k, i in enumerate(a.ids)}         # granwave id -> LAMMPS atom id
    mats = sim.materials
    deck = [f"# granwave export of {Path(scenario).name}: run with  lmp -in {DECK}  (or lammps.file)",
            "units si", "dimension 2", "atom_style sphere", "atom_modify map array", "boundary m m p",
            "comm_modify vel yes", f"read_data {DATA}"]
    for t, (m, r, h) in enumerate(classes, start=1):
        deck.append(f"set type {t} mass {_g(float(mass[keys.index((m, r, h))]))}   # {mats[m].name}, R = {_g(r)} m")
    style, classic = pair_style_of(sim, classes)
    if classic:
        deck += [classic + "   # the granwave law exactly, torque of F_t at the full radius", "pair_coeff * *"]
    else:
        deck.append("pair_style granular   # torque of F_t at R - overlap/2, granwave at R: see docs/lammps.md")
        for ti, (mi, _, _) in enumerate(classes, start=1):
            for tj, (mj, _, _) in enumerate(classes, start=1):
                if tj >= ti:
                    deck.append(f"pair_coeff {ti} {tj} {_law_words(sim.contact, sim.pair_params[mi, mj])}")
    deck += [f"neighbor {_g(sim.skin)} bin", "neigh_modify delay 0 every 1 check yes"]
    fixed = sorted(lid[int(i)] for i in sim.loading.fixed)
    if fixed:
        deck += ["group held id " + " ".join(map(str, fixed)), "group free subtract all held"]
        if sim.contact.damping_model.mass_dependent:
            deck.append("fix freeze held freeze   # m* of a contact with a held disk is the other's mass, as granwave")
    else:
        deck.append("group free union all")
    deck += ["fix integrate free nve/sphere disc", "fix flat all enforce2d"]
    g = np.asarray(sc.supports.gravity, float)
    if np.any(g):
        deck.append(f"fix gravity free gravity {_g(np.hypot(*g))} vector {_g(g[0])} {_g(g[1])} 0.0")
    for k, s in enumerate(sim.loading.static):
        deck += [f"group static{k} id " + " ".join(str(lid[int(i)]) for i in s.disks),
                 f"fix static{k} static{k} addforce {_g(s.force[0])} {_g(s.force[1])} 0.0"]
    for k, (ld, pulse) in enumerate(zip(sc.load, sim.loading.pulses)):
        ux, uy = pulse.direction
        deck += [f"group pulse{k} id " + " ".join(str(lid[int(i)]) for i in pulse.disks),
                 f"variable p{k} equal \"{_pulse_expr(ld)}\"",
                 f"variable p{k}x equal \"v_p{k}*{_g(ux)}\"", f"variable p{k}y equal \"v_p{k}*{_g(uy)}\"",
                 f"fix pulse{k} pulse{k} addforce v_p{k}x v_p{k}y 0.0"]
    disk_mats = sorted(set(a.material.tolist()))
    for m in disk_mats:
        deck.append(f"group mat{m} type " + " ".join(str(t) for t, c in enumerate(classes, 1) if c[0] == m))
    for w, (wa, wb) in enumerate(zip(sim.wall_a, sim.wall_b)):
        axis = _wall_axis(wa, wb)
        plane = f"{'xy'[axis]}plane {_g(wa[axis])} NULL"
        for m in disk_mats:
            deck.append(f"fix wall{w}m{m} mat{m} wall/gran granular "
                        f"{_law_words(sim.contact, sim.pair_params[m, sim.wall_mat[w]])} {plane}")
    r = sc.record
    deck += [f"timestep {_g(sim.dt)}",
             "compute pairs all property/local patom1 patom2 cutoff radius",
             "compute forces all pair/local force p1 p2 dx dy cutoff radius",
             f"dump contacts all local {r.contact_stride} {CONTACT_DUMP} c_pairs[1] c_pairs[2] c_forces[1] "
             "c_forces[2] c_forces[3] c_forces[4] c_forces[5]",
             "dump_modify contacts format float %.17g"]
    if r.disks != "none":
        deck += [f"dump disks all custom {r.disk_stride} {DISK_DUMP} id x y vx vy omegaz",
                 "dump_modify disks sort id format float %.17g"]
    deck += ["thermo 1000", f"run {steps}"]
    atomic_write(out / DECK, lambda p: p.write_text("\n".join(deck) + "\n"))
    meta = {"granwave_lammps": META_FORMAT, "scenario": str(scenario), "dt_s": sim.dt, "steps": steps,
            "contact_stride": r.contact_stride, "disk_stride": r.disk_stride,
            "record_contacts": r.contacts, "record_disks": r.disks,
            "assembly": {"positions": a.positions.tolist(), "radii": a.radii.tolist(),
                         "thickness": a.thickness.tolist(), "material": a.material.tolist(),
                         "materials": [asdict(m) for m in a.materials], "ids": a.ids.tolist(), "tags": a.tags},
            "pulses": [{k: v for k, v in asdict(p).items() if k != "table"} for p in sim.loading.pulses],
            "pair_style": style,
            "parameters": sim.parameters() | {"engine": f"LAMMPS pair_style {style} (granwave export)"}}
    atomic_write(out / META, lambda p: p.write_text(json.dumps(meta, indent=1)))
    return {"deck": out / DECK, "data": out / DATA, "meta": out / META}


# ----------------------------------------------------------------- reading the dumps back

def _frames(path: Path):
    """(timestep, rows as a float array) of each frame of a LAMMPS text dump."""
    with path.open() as fh:
        while True:
            line = fh.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                raise LammpsError(f"{path}: not a LAMMPS text dump (expected 'ITEM: TIMESTEP', got {line[:40]!r})")
            step = int(fh.readline())
            fh.readline()
            n = int(fh.readline())
            line = fh.readline()
            while not line.startswith(("ITEM: ENTRIES", "ITEM: ATOMS")):
                line = fh.readline()
            rows = [fh.readline() for _ in range(n)]
            yield step, np.loadtxt(rows, ndmin=2) if n else np.zeros((0, len(line.split()) - 2))


def read(folder: str | Path):
    """A ``SimulationResult`` from an exported deck's folder after LAMMPS has run it."""
    from granwave.assembly.core import Assembly
    from granwave.dem.loads import Loading, Pulse
    from granwave.results import SimulationResult, parabolic_peak_time
    from granwave.materials import Material

    folder = Path(folder)
    try:
        meta = json.loads((folder / META).read_text())
    except (OSError, ValueError):
        raise LammpsError(f"{folder}: no {META}; give the folder granwave export-lammps wrote (and LAMMPS ran "
                          "its deck in)") from None
    if meta.get("granwave_lammps") != META_FORMAT:
        raise LammpsError(f"{folder / META}: not a granwave export-lammps file of format {META_FORMAT}")
    if not (folder / CONTACT_DUMP).is_file():
        raise LammpsError(f"{folder}: no {CONTACT_DUMP}; run the deck first: cd {folder} && lmp -in {DECK}")
    am = meta["assembly"]
    a = Assembly(np.array(am["positions"]), np.array(am["radii"]), np.array(am["thickness"]),
                 np.array(am["material"]), [Material(**m) for m in am["materials"]], np.array(am["ids"]),
                 tags=am["tags"])
    gid = a.ids                                               # LAMMPS atom id k+1 -> granwave id gid[k]
    dt = meta["dt_s"]
    times, frames = [], []
    for step, rows in _frames(folder / CONTACT_DUMP):
        times.append(step * dt)
        frames.append(rows)
    if not times or times[-1] < meta["steps"] * dt * (1 - 1e-12):
        raise LammpsError(f"{folder / CONTACT_DUMP}: the run did not finish (last frame at step "
                          f"{int(round(times[-1] / dt)) if times else 'none'} of {meta['steps']}); run the deck "
                          "to its end")
    pairs: dict[tuple[int, int], int] = {}
    per_frame = []
    for rows in frames:
        i, j = rows[:, 0].astype(np.int64) - 1, rows[:, 1].astype(np.int64) - 1
        a_id, b_id = gid[i], gid[j]
        swap = a_id > b_id                                        # granwave's order: disk_a < disk_b
        fn = rows[:, 2]
        f_on_i = rows[:, 3:5]
        d_ij = rows[:, 5:7]                                       # x_i - x_j
        # t = (n_y, -n_x) with n from disk_a to disk_b; Ft t acts on disk_b, -Ft t on disk_a
        n = np.where(swap[:, None], d_ij, -d_ij)
        n /= np.hypot(n[:, 0], n[:, 1])[:, None]
        f_on_a = np.where(swap[:, None], -f_on_i, f_on_i)
        ft = -(f_on_a[:, 0] * n[:, 1] - f_on_a[:, 1] * n[:, 0])
        keys = list(zip(np.minimum(a_id, b_id).tolist(), np.maximum(a_id, b_id).tolist()))
        for k in keys:
            pairs.setdefault(k, len(pairs))
        per_frame.append((keys, fn, ft))
    order = sorted(pairs)
    col = {k: c for c, k in enumerate(order)}
    normal = np.zeros((len(times), len(order)))
    tangential = np.zeros_like(normal)
    for f, (keys, fn, ft) in enumerate(per_frame):
        idx = [col[k] for k in keys]
        normal[f, idx] = np.maximum(fn, 0.0)
        tangential[f, idx] = ft
    t = np.array(times)
    top = normal.max(axis=0, initial=0.0)
    closed = np.nonzero(top > 0)[0]
    refine = meta["contact_stride"] == 1 and t.size >= 3
    peak_time = np.array([parabolic_peak_time(t, normal[:, c]) if refine else t[np.argmax(normal[:, c])]
                          for c in closed])
    if meta["record_contacts"] == "all":
        rec = np.arange(len(order))
    else:
        want = {tuple(sorted(map(int, p))) for p in meta["record_contacts"]}
        rec = np.array([c for c, k in enumerate(order) if k in want], np.int64)
    disk = _disks(folder, meta, gid, a)
    return SimulationResult(
        contact_pairs=np.array(order, np.int64).reshape(-1, 2)[rec], contact_time=t,
        contact_normal=normal[:, rec], contact_tangential=tangential[:, rec],
        peak_pairs=np.array(order, np.int64).reshape(-1, 2)[closed], peak_normal=top[closed], peak_time=peak_time,
        wall_peak_pairs=np.zeros((0, 2), np.int64), wall_peak_normal=np.zeros(0), wall_peak_time=np.zeros(0),
        **disk, energy_time=np.zeros(0), energy={}, assembly=a, parameters=meta["parameters"],
        loading=Loading(pulses=[Pulse(**p) for p in meta["pulses"]]))


def _disks(folder: Path, meta: dict, gid: np.ndarray, a) -> dict:
    """Disk frames from disks.dump (spin integrated to a rotation by the trapezoid rule over the frames)."""
    empty = {"disk_ids": np.zeros(0, np.int64), "disk_time": np.zeros(0), "disk_position": np.zeros((0, 0, 2)),
             "disk_velocity": np.zeros((0, 0, 2)), "disk_omega": np.zeros((0, 0)), "disk_rotation": np.zeros((0, 0))}
    if meta["record_disks"] == "none" or not (folder / DISK_DUMP).is_file():
        return empty
    keep = np.arange(a.n) if meta["record_disks"] == "all" else np.sort(a.index_of(meta["record_disks"]))
    t, pos, vel, om = [], [], [], []
    for step, rows in _frames(folder / DISK_DUMP):
        rows = rows[np.argsort(rows[:, 0])][keep]
        t.append(step * meta["dt_s"])
        pos.append(rows[:, 1:3])
        vel.append(rows[:, 3:5])
        om.append(rows[:, 5])
    t, om = np.array(t), np.array(om)
    rot = np.concatenate([np.zeros((1, om.shape[1])), np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t)[:, None], 0)])
    return {"disk_ids": gid[keep], "disk_time": t, "disk_position": np.array(pos), "disk_velocity": np.array(vel),
            "disk_omega": om, "disk_rotation": rot}
