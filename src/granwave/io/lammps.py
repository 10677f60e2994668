"""LAMMPS interop: a scenario as a LAMMPS GRANULAR deck, and LAMMPS dumps back into granwave's results.

``export(scenario, out)`` writes ``in.granwave`` (the deck), ``in.continue`` (the same run from its
newest restart file), ``data.granwave`` (the disks), ``granwave.json`` (the run: time step, strides,
dumps, pulses) and ``assembly.npz`` (the disks and the recorded contacts, for the import).  The deck
dumps what ``[record]`` names and, for the peaks, every contact's normal force at a stride set by
the shortest pulse (docs/lammps.md).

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

``import_run(folder, out)`` streams the dumps into ``results.nc`` (running peaks, histories appended
along time; memory bounded by a chunk; resumable); ``read(folder)`` returns it as a
``SimulationResult``.  docs/lammps.md lists what is refused and why.
"""

from __future__ import annotations

import gzip
import itertools
import json
import os
import secrets
import shutil
import subprocess
import sys
import time
import zipfile
import zlib
from dataclasses import asdict
from pathlib import Path

import h5netcdf
import numpy as np

from granwave.dem import kernels as K
from granwave.io import scenario as scn
from granwave.files import atomic_write
from granwave.results import parabola_vertex

DECK, CONTINUE, DATA, META, ASSEMBLY = "in.granwave", "in.continue", "data.granwave", "granwave.json", "assembly.npz"
DONE, RESTART = "granwave.done", "restart.*.granwave"
EXTRA = "bench"            # the pyproject extra that installs lmp and mpirun (lammps[mpi])
PEAK_SAMPLES = 20          # peak dumps per shortest pulse duration (docs/lammps.md: the error this costs)
CHUNK_ROWS = 1 << 22       # dump values the import holds before it appends them to results.nc
NO_LIMIT = 1e30            # a friction coefficient that never limits (granwave's "friction = None")
CLASSIC_MU_MAX = 1e4       # the largest friction coefficient gran/hooke/history accepts
META_FORMAT = 2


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


def peak_stride(sim, pulses, steps: int) -> int:
    """Steps between the dumps that peaks are taken from: PEAK_SAMPLES samples over the shortest pulse (every
    step without a pulse).  A contact's force rises and falls over about a pulse duration, so the parabola
    through the three samples around its maximum (:func:`running peaks <_Peaks>`) stays close to the
    every-step peak (docs/lammps.md gives the error measured against a dump at every step)."""
    if not pulses:
        return 1
    shortest = min(p.duration for p in pulses)
    return int(max(1, min(steps, np.floor(shortest / (PEAK_SAMPLES * sim.dt) + 1e-9))))


def _asked(sc: scn.Scenario) -> tuple[bool, bool]:
    """Whether [record] names contact histories and disk frames (fields written in the file, not defaults)."""
    given = sc.record.model_fields_set
    return bool(given & {"contacts", "contact_stride"}), bool(given & {"disks", "disk_stride"}) and \
        sc.record.disks != "none"


def _dump_name(kind: str, start: str, gz: bool) -> str:
    return f"{kind}.{start}.bin" if kind == "disks" else f"{kind}.{start}.dump" + (".gz" if gz else "")


def export(scenario: str | Path, out: str | Path, peak_every: int | None = None, compress: bool = True) -> dict:
    """Write the deck, its continuation, the data file, granwave.json and assembly.npz for a scenario; refuse
    what LAMMPS cannot run.

    The deck dumps what ``[record]`` names (contact histories, disk frames at their strides) and, for every
    contact's peak, its normal force every ``peak_every`` steps (default :func:`peak_stride`); contacts as
    gzip text (``dump local/gz``: LAMMPS has no binary local dump; ``compress = False`` for a LAMMPS built
    without its COMPRESS package), disks in LAMMPS's binary dump format; a restart file at the scenario's
    checkpoint cadence (``run.checkpoint_every``, default a tenth of the run), from which ``in.continue``
    goes on.
    """
    from granwave.dem.recorders import ContactRecorder

    sc, base = scn.load(scenario)
    sim = scn.build_simulation(sc, base)
    bad = refusals(sc, sim)
    if bad:
        raise LammpsError(f"{scenario}: no LAMMPS equivalent for " + "; ".join(bad))
    if peak_every is not None and not (int(peak_every) == peak_every and peak_every >= 1):
        raise LammpsError(f"--peak-every {peak_every!r}: give a whole number of steps >= 1 (or leave it out: "
                          "derived from the pulse)")
    a = sim.assembly
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    steps = scn.n_steps(sim, sc)
    r = sc.record
    want_contacts, want_disks = _asked(sc)
    history = np.zeros((0, 2), np.int64)
    if want_contacts:
        rec = ContactRecorder(None if r.contacts == "all" else r.contacts)
        try:
            rec.bind(sim)
        except ValueError as exc:
            raise LammpsError(f"{scenario}: scenario field record.contacts: {exc}") from None
        history = rec.pairs
    disks = np.zeros(0, np.int64)
    if want_disks:
        disks = np.arange(a.n) if r.disks == "all" else np.sort(a.index_of(scn.disk_ids(r.disks, a, "record.disks")))
    every = int(peak_every) if peak_every is not None else peak_stride(sim, sim.loading.pulses, steps)
    checkpoint = sc.run.checkpoint_every or max(1, steps // 10)

    # atom types: one per (material, radius, thickness)
    keys = list(zip(a.material.tolist(), a.radii.tolist(), a.thickness.tolist()))
    classes = sorted(set(keys))
    index = {c: t for t, c in enumerate(classes, start=1)}
    atype = np.array([index[k] for k in keys])
    mass = a.masses()
    span = np.ptp(a.positions, axis=0).max() + 4 * a.radii.max()
    lo, hi = a.positions.min(axis=0) - span, a.positions.max(axis=0) + span
    head = ["granwave export: LAMMPS data file (units si, atom_style sphere)", "",
            f"{a.n} atoms", f"{len(classes)} atom types", "",
            f"{_g(lo[0])} {_g(hi[0])} xlo xhi", f"{_g(lo[1])} {_g(hi[1])} ylo yhi", "-0.5 0.5 zlo zhi", "",
            "Atoms # sphere", ""]
    density = mass / (np.pi * a.radii ** 2)

    def write_data(p):
        with open(p, "w") as fh:
            fh.write("\n".join(head) + "\n")
            for k in range(a.n):
                fh.write(f"{k + 1} {atype[k]} {_g(2 * a.radii[k])} {_g(density[k])} "
                         f"{_g(a.positions[k, 0])} {_g(a.positions[k, 1])} 0.0\n")
    atomic_write(out / DATA, write_data)

    lid = {int(i): k + 1 for k, i in enumerate(a.ids)}         # granwave id -> LAMMPS atom id
    mats = sim.materials
    setup = ["units si", "dimension 2", "atom_style sphere", "atom_modify map array", "boundary m m p",
             "comm_modify vel yes", f"read_data {DATA}"]
    first = {}
    for k, key in enumerate(keys):
        first.setdefault(key, k)
    for t, (m, rad, h) in enumerate(classes, start=1):
        setup.append(f"set type {t} mass {_g(float(mass[first[(m, rad, h)]]))}   # {mats[m].name}, R = {_g(rad)} m")
    style, classic = pair_style_of(sim, classes)
    if classic:
        setup += [classic + "   # the granwave law exactly, torque of F_t at the full radius", "pair_coeff * *"]
    else:
        setup.append("pair_style granular   # torque of F_t at R - overlap/2, granwave at R: see docs/lammps.md")
        for ti, (mi, _, _) in enumerate(classes, start=1):
            for tj, (mj, _, _) in enumerate(classes, start=1):
                if tj >= ti:
                    setup.append(f"pair_coeff {ti} {tj} {_law_words(sim.contact, sim.pair_params[mi, mj])}")
    fixed = sorted(lid[int(i)] for i in sim.loading.fixed)
    if fixed:
        setup += ["group held id " + " ".join(map(str, fixed)), "group free subtract all held"]
    else:
        setup.append("group free union all")
    for k, s in enumerate(sim.loading.static):
        setup.append(f"group static{k} id " + " ".join(str(lid[int(i)]) for i in s.disks))
    for k, pulse in enumerate(sim.loading.pulses):
        setup.append(f"group pulse{k} id " + " ".join(str(lid[int(i)]) for i in pulse.disks))
    disk_mats = sorted(set(a.material.tolist()))
    for m in disk_mats:
        setup.append(f"group mat{m} type " + " ".join(str(t) for t, c in enumerate(classes, 1) if c[0] == m))
    named = r.contacts != "all" and history.size
    if named:          # compute pair/local keeps the pairs with both disks in its group: the named ones' disks
        setup.append("group recorded id " + " ".join(map(str, sorted({lid[int(i)] for i in history.ravel()}))))
    if disks.size and disks.size < a.n:
        setup.append("group disks id " + " ".join(str(k + 1) for k in disks))

    run = [f"neighbor {_g(sim.skin)} bin", "neigh_modify delay 0 every 1 check yes"]
    if fixed and sim.contact.damping_model.mass_dependent:
        run.append("fix freeze held freeze   # m* of a contact with a held disk is the other's mass, as granwave")
    run += ["fix integrate free nve/sphere disc", "fix flat all enforce2d"]
    g = np.asarray(sc.supports.gravity, float)
    if np.any(g):
        run.append(f"fix gravity free gravity {_g(np.hypot(*g))} vector {_g(g[0])} {_g(g[1])} 0.0")
    for k, s in enumerate(sim.loading.static):
        run.append(f"fix static{k} static{k} addforce {_g(s.force[0])} {_g(s.force[1])} 0.0")
    for k, (ld, pulse) in enumerate(zip(sc.load, sim.loading.pulses)):
        ux, uy = pulse.direction
        run += [f"variable p{k} equal \"{_pulse_expr(ld)}\"",
                f"variable p{k}x equal \"v_p{k}*{_g(ux)}\"", f"variable p{k}y equal \"v_p{k}*{_g(uy)}\"",
                f"fix pulse{k} pulse{k} addforce v_p{k}x v_p{k}y 0.0"]
    for w, (wa, wb) in enumerate(zip(sim.wall_a, sim.wall_b)):
        axis = _wall_axis(wa, wb)
        plane = f"{'xy'[axis]}plane {_g(wa[axis])} NULL"
        for m in disk_mats:
            run.append(f"fix wall{w}m{m} mat{m} wall/gran granular "
                       f"{_law_words(sim.contact, sim.pair_params[m, sim.wall_mat[w]])} {plane}")
    run += [f"timestep {_g(sim.dt)}",
            "compute pairs all property/local patom1 patom2 cutoff radius",
            "compute forces all pair/local force p1 p2 dx dy cutoff radius"]
    if named:
        run += ["compute rpairs recorded property/local patom1 patom2 cutoff radius",
                "compute rforces recorded pair/local force p1 p2 dx dy cutoff radius"]
    dumps = []
    local = "local/gz" if compress else "local"
    one = want_contacts and r.contacts == "all" and r.contact_stride <= every
    if not one:
        dumps.append({"kind": "peaks", "stride": every, "peaks": True, "history": False,
                      "columns": "c_pairs[1] c_pairs[2] c_forces[1]"})
    if want_contacts:
        c = "c_rpairs" if named else "c_pairs"
        f = "c_rforces" if named else "c_forces"
        dumps.append({"kind": "contacts", "stride": r.contact_stride, "peaks": one, "history": True,
                      "columns": f"{c}[1] {c}[2] " + " ".join(f"{f}[{q}]" for q in range(1, 6)),
                      "group": "recorded" if named else "all"})
    if disks.size:
        dumps.append({"kind": "disks", "stride": r.disk_stride, "peaks": False, "history": True,
                      "columns": "id x y vx vy omegaz", "group": "disks" if disks.size < a.n else "all"})
    for d in dumps:
        d["pattern"] = _dump_name(d["kind"], "*", compress)

    token = secrets.token_hex(8)

    def deck_of(start: str, head: list[str], note: str) -> str:
        lines = [note] + head + run
        for d in dumps:
            name = _dump_name(d["kind"], start, compress)
            if d["kind"] == "disks":
                lines += [f"dump disks {d['group']} custom {d['stride']} {name} {d['columns']}",
                          "dump_modify disks sort id"]
            else:
                lines += [f"dump {d['kind']} {d.get('group', 'all')} {local} {d['stride']} {name} {d['columns']}",
                          f"dump_modify {d['kind']} format float %.17g" + (" compression_level 1" if compress else "")]
        lines += [f"restart {checkpoint} {RESTART}", "thermo 1000", f"run {steps} upto",
                  f"print \"granwave {token} finished at step $(step)\" file {DONE} screen no"]
        return "\n".join(lines) + "\n"

    atomic_write(out / DECK, lambda p: p.write_text(deck_of(
        "0", setup, f"# granwave export of {Path(scenario).name}: run with  lmp -in {DECK}  (or mpirun -np N lmp "
        f"-in {DECK}); after a stop, continue from the last restart with  lmp -in {CONTINUE}")))
    atomic_write(out / CONTINUE, lambda p: p.write_text(deck_of(
        "$(step)", ["atom_modify map array", f"read_restart {RESTART}", "comm_modify vel yes"],
        f"# continue {DECK} from its newest restart file (groups, pair style and contact history come from it); "
        f"run with  lmp -in {CONTINUE}")))

    def write_assembly(p):
        with open(p, "wb") as fh:
            np.savez(fh, positions=a.positions, radii=a.radii, thickness=a.thickness, material=a.material,
                     ids=a.ids, history=history, disks=disks, tags=np.array(json.dumps(a.tags)),
                     materials=np.array(json.dumps([asdict(m) for m in a.materials])))
    atomic_write(out / ASSEMBLY, write_assembly)
    meta = {"granwave_lammps": META_FORMAT, "scenario": str(scenario), "token": token, "dt_s": sim.dt,
            "steps": steps, "n_disks": a.n, "dumps": dumps, "checkpoint_every": checkpoint,
            "pulses": [{k: v for k, v in asdict(p).items() if k != "table"} for p in sim.loading.pulses],
            "pair_style": style,
            "parameters": sim.parameters() | {"engine": f"LAMMPS pair_style {style} (granwave export)"}}
    atomic_write(out / META, lambda p: p.write_text(json.dumps(meta, indent=1)))
    return {"deck": out / DECK, "continue": out / CONTINUE, "data": out / DATA, "meta": out / META}


# ----------------------------------------------------------------- running the deck

def _binary(name: str) -> str | None:
    here = Path(sys.prefix) / "bin" / name
    return str(here) if here.exists() else shutil.which(name)


def run_deck(folder: str | Path, ranks: int = 1, deck: str = DECK) -> float:
    """Run an exported deck in its folder with ``lmp`` (under ``mpirun -np ranks`` when ranks > 1), its log in
    log.lammps; returns the wall time.  A missing LAMMPS or a failed run is one line (LammpsError)."""
    folder = Path(folder)
    lmp, mpirun = _binary("lmp"), _binary("mpirun")
    if lmp is None:
        raise LammpsError(f"LAMMPS is not installed (no lmp on PATH): pip install \"granwave[{EXTRA}]\" "
                          "(LAMMPS and MPICH from PyPI), or put your own lmp on PATH")
    if ranks > 1 and mpirun is None:
        raise LammpsError(f"--ranks {ranks} needs mpirun: pip install \"granwave[{EXTRA}]\" (lammps[mpi])")
    cmd = ([mpirun, "-np", str(ranks)] if ranks > 1 else []) + [lmp, "-in", deck, "-log", "log.lammps", "-nocite",
                                                                 "-screen", "none"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode:
        log = (folder / "log.lammps").read_text(errors="replace") if (folder / "log.lammps").is_file() else ""
        err = [ln for ln in (log + p.stdout + p.stderr).splitlines() if "ERROR" in ln]
        raise LammpsError(f"{folder / deck}: LAMMPS stopped ({err[0].strip() if err else f'exit {p.returncode}'}); "
                          f"see {folder / 'log.lammps'}")
    return wall


# ----------------------------------------------------------------- reading the dumps back, as a stream

class DumpError(LammpsError):
    """A dump that is cut short, or is not the one this folder's deck writes."""


def _text_frames(path: Path, offset: int, columns: str):
    """(step, byte offset after the frame, rows) of each frame of a LAMMPS text dump (gzip or plain) from
    byte ``offset`` of its uncompressed text."""
    opener = gzip.open if path.suffix == ".gz" else open
    ncol = len(columns.split())
    with opener(path, "rb") as fh:
        fh.seek(offset)
        while True:
            at = fh.tell()
            try:
                line = fh.readline()
                if not line:
                    return
                where = f"{path}, byte {at}"
                if not line.startswith(b"ITEM: TIMESTEP"):
                    raise DumpError(f"{where}: not a LAMMPS dump frame (expected 'ITEM: TIMESTEP', got "
                                    f"{line[:40].decode(errors='replace')!r}); the file is damaged or not a dump")
                head = [fh.readline() for _ in range(3)]
                step, n = int(head[0]), int(head[2])
                label = fh.readline()
                while label.endswith(b"\n") and not label.startswith((b"ITEM: ENTRIES", b"ITEM: ATOMS")):
                    label = fh.readline()
                if not label.endswith(b"\n"):
                    raise EOFError(f"the header of the frame at step {step} ends early")
                got = label.split(maxsplit=2)[2].decode().strip() if label.count(b" ") >= 2 else ""
                if got != columns:
                    raise DumpError(f"{where}, frame at step {step}: columns {got!r}, not this deck's {columns!r}; "
                                    "the dump is from another deck: run this folder's deck again")
                lines = list(itertools.islice(fh, n))
                values = np.fromstring(b"".join(lines), sep=" ") if n else np.zeros(0)
            except (EOFError, zlib.error, gzip.BadGzipFile, ValueError, IndexError, UnicodeDecodeError) as exc:
                if isinstance(exc, DumpError):
                    raise
                raise DumpError(f"{path}, byte {at}: the frame there is cut short or damaged ({exc}); the run "
                                "stopped while writing it, or the file was copied in part") from None
            if len(lines) != n or values.size != n * ncol:
                raise DumpError(f"{path}, frame at step {step} (byte {at}): cut short, {len(lines)} of its {n} rows; "
                                "the run stopped while writing it, or the file was copied in part")
            yield step, fh.tell(), values.reshape(n, ncol)


def _binary_frames(path: Path, offset: int, columns: str):
    """(step, byte offset after the frame, rows) of each frame of a LAMMPS binary dump (dump custom to *.bin;
    the layout of LAMMPS's reader_native_bin.cpp, revision 2)."""
    ncol = len(columns.split())
    with open(path, "rb") as fh:
        fh.seek(offset)

        def take(fmt_or_n, count=1):
            size = np.dtype(fmt_or_n).itemsize * count if isinstance(fmt_or_n, str) else fmt_or_n
            data = fh.read(size)
            if len(data) != size:
                raise EOFError(f"{len(data)} of {size} bytes")
            return np.frombuffer(data, dtype=np.dtype(fmt_or_n), count=count) if isinstance(fmt_or_n, str) else data

        while True:
            at = fh.tell()
            if not fh.peek(1)[:1]:
                return
            try:
                step = int(take("<i8")[0])
                if step < 0:                                   # revision >= 2: magic string, endian, revision
                    take(-step)
                    take("<i4", 2)
                    step = int(take("<i8")[0])
                n = int(take("<i8")[0])
                triclinic = int(take("<i4")[0])
                take("<i4", 6)
                take("<f8", 9 if triclinic else 6)
                size_one = int(take("<i4")[0])
                units = int(take("<i4")[0])
                take(units)
                if take(1) != b"\0":
                    take("<f8")
                got = take(int(take("<i4")[0])).decode(errors="replace").strip()
                if got != columns or size_one != ncol:
                    raise DumpError(f"{path}, byte {at}, frame at step {step}: columns {got!r}, not this deck's "
                                    f"{columns!r}; the dump is from another deck: run this folder's deck again")
                chunks = [take("<f8", int(take("<i4")[0])) for _ in range(int(take("<i4")[0]))]
            except EOFError as exc:
                raise DumpError(f"{path}, byte {at}: the frame there is cut short ({exc}); the run stopped while "
                                "writing it, or the file was copied in part") from None
            values = np.concatenate(chunks) if chunks else np.zeros(0)
            if values.size != n * ncol:
                raise DumpError(f"{path}, frame at step {step} (byte {at}): {values.size // ncol} of its {n} rows; "
                                "the file is damaged")
            yield step, fh.tell(), values.reshape(n, ncol)


def _parts(folder: Path, dump: dict) -> list[tuple[int, Path]]:
    """The files of one dump, (first step, path), in order: the run's, then each continuation's."""
    head, tail = dump["pattern"].split("*")
    found = []
    for p in folder.glob(dump["pattern"]):
        mid = p.name[len(head):len(p.name) - len(tail)]
        if mid.isdigit():
            found.append((int(mid), p))
    return sorted(found)


class _Peaks:
    """Every contact's largest sampled normal force, with the samples either side of it, kept frame by frame.

    Contacts are keys i * n + j of LAMMPS atom indices (i < j); a contact missing from a frame is open
    (force 0).  :meth:`result` refines each maximum by the parabola through its three samples
    (``parabolic_peak_time``'s vertex): the time always, the force too when the dump skipped steps.
    """

    NAMES = ("keys", "best", "before", "after", "best_step", "prev", "waiting")

    def __init__(self, data: dict | None = None):
        if data is None:
            data = {"keys": np.zeros(0, np.int64), "best_step": np.zeros(0, np.int64),
                    "waiting": np.zeros(0, bool)} | {k: np.zeros(0) for k in ("best", "before", "after", "prev")}
        self.__dict__.update({k: np.array(data[k]) for k in self.NAMES})

    def state(self) -> dict:
        return {k: getattr(self, k) for k in self.NAMES}

    def frame(self, step: int, first: bool, keys: np.ndarray, fn: np.ndarray) -> None:
        new = np.setdiff1d(keys, self.keys)
        if new.size:
            merged = np.union1d(self.keys, new)
            at = np.searchsorted(merged, self.keys)
            for name in self.NAMES[1:]:
                old = getattr(self, name)
                grown = np.zeros(merged.size, old.dtype)
                grown[at] = old
                setattr(self, name, grown)
            self.keys = merged
        v = np.zeros(self.keys.size)
        v[np.searchsorted(self.keys, keys)] = np.maximum(fn, 0.0)
        self.after[self.waiting] = v[self.waiting]
        self.waiting[:] = False
        up = v > self.best
        self.best[up] = v[up]
        self.before[up] = np.nan if first else self.prev[up]
        self.best_step[up] = step
        self.waiting[up] = True
        self.after[up] = np.nan
        self.prev = v

    def result(self, n: int, gid: np.ndarray, dt: float, stride: int):
        """(pairs by granwave id, peak force, time of peak) of the contacts that closed, by (disk_a, disk_b)."""
        c = np.nonzero(self.best > 0)[0]
        f, fb, fa = self.best[c], self.before[c], self.after[c]
        t = self.best_step[c] * dt
        shift, top = parabola_vertex(fb, f, fa)
        t = t + shift * stride * dt
        if stride > 1:        # the samples skip the maximum: the parabola's vertex estimates it
            f = top
        ia, ib = gid[self.keys[c] // n], gid[self.keys[c] % n]
        pairs = np.stack([np.minimum(ia, ib), np.maximum(ia, ib)], 1)
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        return pairs[order], f[order], t[order]


def _contact_rows(rows: np.ndarray, n: int, gid: np.ndarray):
    """(contact keys, F_n, F_t along t = (n_y, -n_x), n from disk_a to disk_b) of a compute pair/local frame."""
    i, j = rows[:, 0].astype(np.int64) - 1, rows[:, 1].astype(np.int64) - 1
    if rows.shape[0] and (min(i.min(), j.min()) < 0 or max(i.max(), j.max()) >= n):
        raise ValueError(f"atom ids up to {max(i.max(), j.max()) + 1}, beyond this export's {n} disks")
    keys = np.minimum(i, j) * n + np.maximum(i, j)
    if rows.shape[1] < 7:
        return keys, rows[:, 2], None
    swap = gid[i] > gid[j]                                    # granwave's order: disk_a < disk_b
    f_on_i, d_ij = rows[:, 3:5], rows[:, 5:7]                 # force on I, x_I - x_J
    nvec = np.where(swap[:, None], d_ij, -d_ij)
    nvec = nvec / np.hypot(nvec[:, 0], nvec[:, 1])[:, None]
    f_on_a = np.where(swap[:, None], -f_on_i, f_on_i)         # Ft t acts on disk_b, -Ft t on disk_a
    ft = -(f_on_a[:, 0] * nvec[:, 1] - f_on_a[:, 1] * nvec[:, 0])
    return keys, rows[:, 2], ft


def _load_export(folder: Path):
    from granwave.assembly.core import Assembly
    from granwave.materials import Material

    try:
        meta = json.loads((folder / META).read_text())
    except (OSError, ValueError):
        raise LammpsError(f"{folder}: no {META}; give the folder granwave export-lammps wrote (and LAMMPS ran "
                          "its deck in)") from None
    if meta.get("granwave_lammps") != META_FORMAT:
        raise LammpsError(f"{folder / META}: not a granwave export-lammps file of format {META_FORMAT}; export "
                          "the scenario again with this granwave")
    try:
        with np.load(folder / ASSEMBLY, allow_pickle=False) as z:
            arr = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, KeyError):
        raise LammpsError(f"{folder / ASSEMBLY}: missing or damaged; export the scenario again") from None
    a = Assembly(arr["positions"], arr["radii"], arr["thickness"], arr["material"],
                 [Material(**m) for m in json.loads(str(arr["materials"]))], arr["ids"],
                 tags=json.loads(str(arr["tags"])))
    return meta, a, arr["history"].reshape(-1, 2), arr["disks"]


def _skeleton(path: Path, meta: dict, a, history: np.ndarray, disks: np.ndarray) -> None:
    """results.nc with every fixed part written and its time axes (and the peaks) empty and unlimited."""
    from granwave.dem.loads import Loading, Pulse
    from granwave.results import SimulationResult

    c, nd = history.shape[0], disks.size
    one = np.zeros(1 if nd else 0)
    res = SimulationResult(
        contact_pairs=history, contact_time=np.zeros(1), contact_normal=np.zeros((1, c)),
        contact_tangential=np.zeros((1, c)), peak_pairs=np.zeros((0, 2), np.int64), peak_normal=np.zeros(0),
        peak_time=np.zeros(0), wall_peak_pairs=np.zeros((0, 2), np.int64), wall_peak_normal=np.zeros(0),
        wall_peak_time=np.zeros(0), disk_ids=a.ids[disks], disk_time=one, disk_position=np.zeros((one.size, nd, 2)),
        disk_velocity=np.zeros((one.size, nd, 2)), disk_omega=np.zeros((one.size, nd)),
        disk_rotation=np.zeros((one.size, nd)), energy_time=np.zeros(0), energy={}, assembly=a,
        parameters=meta["parameters"], loading=Loading(pulses=[Pulse(**p) for p in meta["pulses"]]))
    enc = {}
    for name, var in res.dataset.data_vars.items():
        if var.dims[:1] in (("time",), ("disk_time",)) and all(var.shape[1:]):
            per = int(np.prod(var.shape[1:]))
            enc[name] = {"chunksizes": (max(1, min(256, 2 ** 18 // per)),) + tuple(min(s, 2 ** 18) for s in var.shape[1:])}
    unlimited = [d for d in ("time", "disk_time", "peak_contact") if d in res.dataset.dims]
    atomic_write(path, lambda p: res.dataset.to_netcdf(p, engine="h5netcdf", unlimited_dims=unlimited, encoding=enc))
    with h5netcdf.File(path, "a") as nc:
        nc.resize_dimension("time", 0)
        if nd:
            nc.resize_dimension("disk_time", 0)


def _source(folder: Path, meta: dict, files) -> str:
    """What an interrupted import must find again to resume: the export's token and every dump's size."""
    return json.dumps([meta["token"]] + [[p.name, p.stat().st_size] for _, p in files])


def import_run(folder: str | Path, out: str | Path, chunk_rows: int = CHUNK_ROWS, state_every_s: float = 10.0) -> Path:
    """Stream an exported, run deck's dumps into ``out/results.nc``; returns its path.

    The dumps are read frame by frame; peaks are kept running (:class:`_Peaks`) and the recorded
    histories are appended to results.nc along ``time`` and ``disk_time`` every ``chunk_rows`` dump rows,
    so memory is bounded by a chunk (or one frame, if larger) and the contacts' peaks, not by the run.
    At most every ``state_every_s`` seconds the import saves where it is (``.lammps-import.npz`` beside a
    ``.results.partial.nc``); run it again after an interruption and it goes on from there.
    """
    folder, out = Path(folder), Path(out)
    meta, a, history, disks = _load_export(folder)
    n, gid, dt, steps = a.n, a.ids, meta["dt_s"], meta["steps"]
    parts = {d["kind"]: _parts(folder, d) for d in meta["dumps"]}
    for d in meta["dumps"]:
        if not parts[d["kind"]]:
            raise LammpsError(f"{folder}: no {d['pattern']}; run the deck first: cd {folder} && lmp -in {DECK}")
    done = folder / DONE
    if not done.is_file():
        raise LammpsError(f"{folder}: the run did not finish (no {DONE}); continue it from its last restart: "
                          f"cd {folder} && lmp -in {CONTINUE}")
    if meta["token"] not in done.read_text(errors="replace"):
        raise DumpError(f"{done}: written by another deck's run, not this export's; run this folder's {DECK}")
    out.mkdir(parents=True, exist_ok=True)
    partial, state_path = out / ".results.partial.nc", out / ".lammps-import.npz"
    source = _source(folder, meta, [f for d in meta["dumps"] for f in parts[d["kind"]]])
    state = None
    if partial.is_file() and state_path.is_file():
        try:
            with np.load(state_path, allow_pickle=False) as z:
                state = {k: z[k] for k in z.files}
            if str(state["source"]) != source:
                state = None
            else:
                h5netcdf.File(partial, "r").close()
        except (OSError, ValueError, zipfile.BadZipFile, KeyError):
            state = None                   # a state from another run, or a file a hard kill left broken
    if state is None:
        _skeleton(partial, meta, a, history, disks)
        state = {"stage": 0, "part": 0, "offset": 0, "last_step": -1, "n_time": 0, "n_disk_time": 0,
                 "rotation": np.zeros(disks.size), "omega": np.zeros(disks.size), "disk_t": np.nan}
    peaks = _Peaks(state if "keys" in state else None)
    pos = {k: int(state[k]) for k in ("stage", "part", "offset", "last_step", "n_time", "n_disk_time")}
    rotation, omega, disk_t = np.array(state["rotation"]), np.array(state["omega"]), float(state["disk_t"])
    hi, hj = a.index_of(history[:, 0]), a.index_of(history[:, 1])
    hk = np.minimum(hi, hj).astype(np.int64) * n + np.maximum(hi, hj)
    hist_order = np.argsort(hk)
    hist_sorted = hk[hist_order]
    disk_lid = disks + 1
    peak_every = next(d["stride"] for d in meta["dumps"] if d["peaks"])
    saved = time.perf_counter()

    with h5netcdf.File(partial, "a") as nc:
        buf: dict[str, list] = {}
        axes = [(axis, key, [(name, nc.variables[name]) for name in names if name in nc.variables])
                for axis, key, names in (("time", "n_time", ("time", "normal_force", "tangential_force")),
                                         ("disk_time", "n_disk_time", ("disk_time", "position", "velocity", "spin",
                                                                      "rotation")))]

        def flush():
            for axis, key, names in axes:
                if not buf.get(axis):
                    continue
                start, k = pos[key], len(buf[axis])
                nc.resize_dimension(axis, start + k)
                for name, var in names:
                    var[start:start + k] = np.asarray(buf.pop(name))
                pos[key] = start + k
            buf.clear()
            nc.flush()

        def save_state():
            data = {k: np.array(v) for k, v in pos.items()} | peaks.state() | {
                "rotation": rotation, "omega": omega, "disk_t": np.array(disk_t), "source": np.array(source)}

            def write(p):
                with open(p, "wb") as fh:
                    np.savez(fh, **data)
            atomic_write(state_path, write)

        rows_held = 0
        for stage, d in enumerate(meta["dumps"]):
            if stage < pos["stage"]:
                continue
            files = parts[d["kind"]]
            frames = _binary_frames if d["kind"] == "disks" else _text_frames
            stride = d["stride"]
            for k in range(pos["part"], len(files)):
                first_step, path = files[k]
                stop = files[k + 1][0] if k + 1 < len(files) else None
                for step, after, rows in frames(path, pos["offset"], d["columns"]):
                    if stop is not None and step >= stop:
                        break
                    expect = 0 if pos["last_step"] < 0 else pos["last_step"] + stride
                    if step != expect:
                        raise DumpError(f"{path}: a frame at step {step} where step {expect} was due (every "
                                        f"{stride} steps from 0); frames are missing, or the dump is from another deck")
                    try:
                        if d["kind"] == "disks":
                            ids = rows[:, 0].astype(np.int64)
                            at = np.searchsorted(ids, disk_lid) if ids.size else np.zeros(disk_lid.size, np.int64)
                            if ids.size != disk_lid.size or np.any(ids[np.minimum(at, ids.size - 1)] != disk_lid):
                                raise ValueError(f"{ids.size} disks, not the {disk_lid.size} this deck dumps")
                            r = rows[at]
                            t = step * dt
                            if np.isfinite(disk_t):
                                rotation = rotation + 0.5 * (r[:, 5] + omega) * (t - disk_t)
                            omega, disk_t = r[:, 5].copy(), t
                            for name, v in (("disk_time", t), ("position", r[:, 1:3]), ("velocity", r[:, 3:5]),
                                            ("spin", r[:, 5]), ("rotation", rotation)):
                                buf.setdefault(name, []).append(v)
                        else:
                            keys, fn, ft = _contact_rows(rows, n, gid)
                            if d["peaks"]:
                                peaks.frame(step, pos["last_step"] < 0, keys, fn)
                            if d["history"]:
                                j = np.searchsorted(hist_sorted, keys)
                                hit = j < hist_sorted.size
                                hit[hit] = hist_sorted[j[hit]] == keys[hit]
                                col = hist_order[j[hit]]
                                fnr, ftr = np.zeros(history.shape[0]), np.zeros(history.shape[0])
                                fnr[col] = np.maximum(fn[hit], 0.0)
                                ftr[col] = ft[hit]
                                for name, v in (("time", step * dt), ("normal_force", fnr), ("tangential_force", ftr)):
                                    buf.setdefault(name, []).append(v)
                    except ValueError as exc:
                        raise DumpError(f"{path}, frame at step {step}: {exc}; the dump is from another deck: "
                                        "run this folder's deck again") from None
                    pos["last_step"], pos["offset"] = step, after
                    # what this frame holds until the next flush: its rows, or what it appended, whichever is more
                    rows_held += max(rows.size, 2 * history.shape[0] + 6 * disks.size if d["history"] else 0) + 64
                    if rows_held >= chunk_rows:
                        flush()
                        rows_held = 0
                        if time.perf_counter() - saved >= state_every_s:
                            save_state()
                            saved = time.perf_counter()
                pos["part"], pos["offset"] = k + 1, 0
            last = steps - steps % stride
            if pos["last_step"] != last:
                raise DumpError(f"{files[-1][1]}: its last frame is at step {pos['last_step']}, not {last}; the run "
                                f"stopped early: continue it (cd {folder} && lmp -in {CONTINUE})")
            flush()
            pos.update(stage=stage + 1, part=0, offset=0, last_step=-1)
            save_state()
            saved = time.perf_counter()
        pairs, top, when = peaks.result(n, gid, dt, peak_every)
        nc.resize_dimension("peak_contact", top.size)
        for name, v in (("peak_contact", np.arange(top.size)), ("peak_disk_a", pairs[:, 0]),
                        ("peak_disk_b", pairs[:, 1]), ("peak_normal_force", top), ("time_of_peak", when)):
            nc.variables[name][:] = v
    final = out / "results.nc"
    os.replace(partial, final)
    state_path.unlink(missing_ok=True)
    return final


def read(folder: str | Path):
    """A ``SimulationResult`` from an exported deck's folder after LAMMPS has run it (streamed through a
    temporary results.nc)."""
    import tempfile

    from granwave.results import SimulationResult

    with tempfile.TemporaryDirectory() as tmp:
        return SimulationResult.open(import_run(folder, tmp))
