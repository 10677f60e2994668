"""The report's porous plates (Paper G): speeds and attenuation read off simulated isochromatics.

Each plate of Tables 1-4 that a reference figure needs is run once on the
report's 254 x 305 x 6.4 mm plate (half model, 2 mm elements grading to half
the ligament at the holes and, on the Table 4 plates, to a tenth of the hole
radius on the rims of the column below the charge; the 20 camera frames of
Paper G), then measured as
the report did: the half-order fringe front's speed along theta = 0, 15 and 30
degrees over the porous zone, normalised by the unflawed plate's speed read the
same way, and k of Table 4 from the peak fringe order around each hole below
the charge.  23 plates; two worker processes (the runs are independent).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwave.analysis.waves import arrival_time, wave_speed
from granwave.porous import geometry as G
from granwave.porous import measure as Me
from granwave.porous import mesh as M
from granwave.porous import solver as S
from granwave.porous.experiment import run_plate
from granwave.report.photoelastic import paper_g_camera_times
from granwave.report.reproduce import Part, asked

MESH_SIZE = 2e-3          # ~10 elements per P wavelength of the 10 us pulse; docs/porous.md compares 1.5 and 1 mm
ANGLES = (0.0, 15.0, 30.0)
FIGURE_FRAMES = (7, 10, 15)      # Fig. 5's frames
WORKERS = 2
# the B hole (mm) as porous as A's 6.3 mm holes at 12.7 mm pitch, by each array's own formula
B_SAME_POROSITY = round(G.diameter_for("B", 12.7e-3, G.porosity("A", 12.7e-3, 6.3e-3)) * 1e3, 2)


@dataclass(frozen=True)
class Spec:
    geometry: str | None          # None: the unflawed plate
    pitch_mm: float = 0.0
    diameter_mm: float = 0.0
    saturated: bool = False

    @property
    def name(self) -> str:
        if self.geometry is None:
            return "unflawed"
        return f"{self.geometry}_{self.pitch_mm:g}_{self.diameter_mm:g}{'_wet' if self.saturated else ''}"

    def plate(self) -> G.Plate:
        if self.geometry is None:
            return G.Plate()
        return G.Plate(holes=G.HoleArray(self.geometry, self.pitch_mm * 1e-3, self.diameter_mm * 1e-3),
                       saturated=self.saturated)


def table4_spec(g, pitch, sat, eta) -> Spec:
    """The plate of a Table 4 row: the Tables 1-3 row of that porosity, or the diameter that gives it."""
    row = G.table_row(g, pitch, eta, sat)
    if row is not None and abs(row[3] - eta) <= G.ROUNDING:
        d = row[2]
    else:
        d = round(G.diameter_for("A", pitch * 1e-3, eta / 100) * 1e3, 2)   # Table 4 quotes the A formula
    return Spec(g, pitch, d, sat)


UNFLAWED = Spec(None)
A127 = tuple(Spec("A", 12.7, d) for d in (3.2, 6.3, 9.5, 11.1, 11.9))       # Table 1, the five 12.7 mm models
A63, A95, A111, A119 = A127[1:]
PITCH = (Spec("A", 6.4, 4.8), A95, Spec("A", 25.4, 19.8))                  # ~44-48 % at the three pitches
B63, B95, B_SAME = (Spec("B", 12.7, d) for d in (6.3, 9.5, B_SAME_POROSITY))
WET = tuple(Spec("A", 12.7, d, True) for d in (6.3, 9.5, 11.9))
ATTENUATION = {"porous.attenuation_A_25_4_dry_11": ("A", 25.4, "dry", 11),
               "porous.attenuation_A_12_7_dry_20": ("A", 12.7, "dry", 20),
               "porous.attenuation_B_12_7_dry_46": ("B", 12.7, "dry", 46),
               "porous.attenuation_A_12_7_wet_20": ("A", 12.7, "wet", 20)}
# a / 10, not the porous default a / 20: half the steps; on A 12.7/6.3 and B 25.4/12.7 a / 20 moves the first
# hole's peak fringe order by 1.3 and 0.9 % and k by 1.6 and 2.4 % (docs/porous.md); the old 1/16 of the
# circumference was 13 and 7 % low there
RIM_PER_RADIUS = 10
TABLE4_PLATES = frozenset(table4_spec(g, p, sat, eta) for g, p, sat, eta, _ in G.TABLE4)
SHEAR = "homalite.plate_s_wave_speed"       # its own run (shear_speed), on no plate of these
# the plates each id is measured on; every speed is read against the unflawed plate's
NEEDS = {"homalite.plate_p_wave_speed": (UNFLAWED,),
         "porous.geomA_speed_drop_0_to_20": (UNFLAWED, *A127),
         "porous.geomA_speed_at_70": (UNFLAWED, *A127),
         "porous.geomA_angle30_drop_9_6mm": (UNFLAWED, A95, A111, A119),
         "porous.speed_rises_with_pitch": (UNFLAWED, *PITCH),
         "porous.geomB_slower_than_A": (UNFLAWED, A63, A95, B63, B_SAME, B95),
         "porous.geomB_speed_rises_with_angle": (UNFLAWED, B63, B95),
         "porous.saturated_slower_above_20": (UNFLAWED, A63, A95, A119, *WET)} | {
    rid: (UNFLAWED, *(table4_spec(g, p, sat, eta) for g, p, sat, eta, _ in G.TABLE4)) for rid in ATTENUATION}


def specs(ids=None) -> list[Spec]:
    """The plates the reference figures of ``ids`` need (None: every id; Tables 1-4, Table 1 row 4 left out, see
    the data check)."""
    out = []
    for s in (s for rid, plates in NEEDS.items() if asked(ids, rid) for s in plates):
        if s not in out:
            out.append(s)
    return out


def rim_size(spec: Spec, size: float = MESH_SIZE) -> float:
    """The column's rim elements: a / RIM_PER_RADIUS on the Table 4 plates, whose rim fringe orders k is fitted to;
    the other holes' size on plates read for their speeds only (the front runs in the ligaments; their speeds are
    converged at it, docs/porous.md), which keeps their step 2-8 x longer."""
    hs = M.hole_element_size(spec.plate(), size)
    return min(hs, spec.diameter_mm * 1e-3 / 2 / RIM_PER_RADIUS) if spec in TABLE4_PLATES else hs


def simulate(spec: Spec, keep_frames: bool = False, size: float = MESH_SIZE) -> dict:
    """One plate (:func:`granwave.porous.experiment.run_plate`): its speeds at ANGLES, its hole attenuation (the
    unflawed plate's at the depths of the 12.7 mm holes), and (``keep_frames``) its 20 frames."""
    run = run_plate(spec.plate(), S.Charge(), paper_g_camera_times(), ANGLES, size, rim_size=rim_size(spec, size))
    if run.errors:
        th, msg = next(iter(run.errors.items()))
        raise ValueError(f"plate {spec.name}, theta = {th:g} deg: {msg}")
    out = dict(spec=spec, porosity=run.plate.porosity, nodes=run.nodes, dt=run.result.dt, speeds=run.speeds)
    if run.attenuation is not None:
        a = run.attenuation
        out["attenuation"] = dict(y=a.y, n_max=a.n_max, k=a.k)
    else:
        y = -G.Plate(holes=G.HoleArray("A", 12.7e-3, 6.3e-3)).hole_centres()[:, 1]
        y = np.unique(y)
        n = Me.peak_along(run.result, y)
        out["attenuation"] = dict(y=y, n_max=n, k=Me.fit_attenuation(y, n)[0])
    if keep_frames:
        for f in run.frames:
            f.fringe_order = f.fringe_order.astype(np.float32)
        out["frames"] = run.frames
    return out


def shear_speed(size: float = MESH_SIZE) -> float:
    """S speed of the unflawed plate: peak arrival of u_x below a tangential edge load (no P wave goes straight
    down from it), the half plate held antisymmetric (u_y = 0 on x = 0)."""
    plate = G.Plate()
    pm = M.build(plate, size)
    model = S.assemble(pm, plate, symmetry="antimirror")
    depths = np.arange(40e-3, 201e-3, 20e-3)
    nodes = [int(np.argmin(pm.p[0] ** 2 + (pm.p[1] + d) ** 2)) for d in depths]
    r = S.run(model, S.Charge(direction="tangential"), 180e-6, probes=pm.p[:, nodes].T)
    arr = [arrival_time(r.probe_time, np.abs(r.probe_u[:, i, 0])) for i in range(len(nodes))]
    return wave_speed(-pm.p[1, nodes], np.array(arr)).speed


FIGURE_PLATES = (*PITCH, B95, WET[1])    # the plates whose frames the figures draw


def _job(spec: Spec) -> dict:
    return simulate(spec, keep_frames=spec in FIGURE_PLATES)


@dataclass
class Plates:
    """Plates queued on worker processes (:func:`start`); :meth:`collect` waits for them."""

    pool: ProcessPoolExecutor
    jobs: list
    shear: object = None

    def collect(self, progress=None) -> tuple[dict[str, dict], float | None]:
        """Every plate's run by name, and the shear-speed run (None when not asked)."""
        total = len(self.jobs) + 1
        done = {}
        try:
            for k, job in enumerate(self.jobs):
                res = job.result()
                done[res["spec"].name] = res
                if progress:
                    progress(k + 1, total)
            cs = self.shear.result() if self.shear else None
        finally:
            self.pool.shutdown(cancel_futures=True)
        if progress:
            progress(total, total)
        return done, cs


def start(workers: int = WORKERS, ids=None) -> Plates:
    """Queue the plates of :func:`specs` (of ``ids``; None: every id), the slowest (finest hole meshes) first, and
    the shear-speed run when the S speed is asked, on ``workers`` processes; they run while the caller goes on."""
    todo = sorted(specs(ids), key=rim_size)
    # fork (Linux's default): the workers inherit the imports, and a caller's unguarded script is not re-run.
    # They are forked at the first submit, before the caller starts threads of its own.
    pool = ProcessPoolExecutor(max_workers=workers)
    shear = pool.submit(shear_speed) if asked(ids, SHEAR) else None
    return Plates(pool, [pool.submit(_job, s) for s in todo], shear)


def run_all(progress=None, workers: int = WORKERS, ids=None) -> tuple[dict[str, dict], float | None]:
    """The plates of :func:`start`, run to the end."""
    return start(workers, ids).collect(progress)


def _ratio(runs, spec: Spec, theta: float = 0.0) -> float:
    return float(runs[spec.name]["speeds"][theta] / runs["unflawed"]["speeds"][theta])


def _k_mm(runs, spec: Spec) -> float:
    return float(runs[spec.name]["attenuation"]["k"] * 1e-3)


def reproduce(progress=None, ids=None, plates: Plates | None = None) -> Part:
    """Paper G's figures (``porous.``) and the plate speeds (``homalite.plate_``), measured on simulated plates;
    of ``ids`` only (None: every id), on the plates they need (:data:`NEEDS`).  ``plates``: those already
    queued by :func:`start`."""
    runs, cs = (plates or start(ids=ids)).collect(progress)
    out: dict[str, dict] = {}
    fringe = ("half-order fringe front along theta = 0 over the zone's stretch (Paper G, Fig. 3), "
              "least-squares line of its position in the 20 camera frames")
    if asked(ids, "homalite.plate_p_wave_speed"):
        unf = runs["unflawed"]
        out["homalite.plate_p_wave_speed"] = dict(
            computed=float(unf["speeds"][0.0]), status="calibration_target",
            measure="speed of the " + fringe + " in the unflawed 254 x 305 mm plate",
            measure_value={f"theta {th:g}": float(v) for th, v in unf["speeds"].items()},
            reason="the plate's E and nu are derived from 2140 and 1220 m/s (with Dally & Riley's density), so "
                   "agreement checks the solver and the fringe reading, not a prediction")
    if cs is not None:
        out[SHEAR] = dict(
            computed=float(cs), status="calibration_target",
            measure="peak arrival of u_x below a tangential edge pulse, least-squares line over 40-200 mm depth",
            reason="as for the P speed: the moduli were derived from these speeds")
    a127 = {s.diameter_mm: _ratio(runs, s) for s in A127 if s.name in runs}     # of the 12.7 mm plates that ran
    curve = {f"{100 * G.porosity('A', 12.7e-3, d * 1e-3):.0f} % ({d} mm)": v for d, v in a127.items()}
    if asked(ids, "porous.geomA_speed_drop_0_to_20"):
        out["porous.geomA_speed_drop_0_to_20"] = dict(
            computed=1.0 - a127[6.3], measure="1 - v(20 %)/v(0): " + fringe + ", 12.7 mm pitch, 6.3 mm holes, "
            "normalised by the unflawed plate read the same way", measure_value=curve,
            reason="a linear-elastic plate with holes; the leading front runs down the solid ligaments between the "
                   "hole columns, so the drop is smaller than measured")
    if asked(ids, "porous.geomA_speed_at_70"):
        out["porous.geomA_speed_at_70"] = dict(
            computed=a127[11.9], measure="v/v0 at 12.7 mm pitch, 11.9 mm holes (69 %), same reading",
            measure_value=curve, reason="no material damping, no cracking at the ligaments; see the curve")
    if asked(ids, "porous.geomA_angle30_drop_9_6mm"):
        ang = {s.diameter_mm: 1.0 - _ratio(runs, s, 30.0) / _ratio(runs, s, 0.0) for s in (A95, A111, A119)}
        out["porous.geomA_angle30_drop_9_6mm"] = dict(
            computed=ang[9.5], measure="1 - v(30 deg)/v(0 deg), each normalised by the unflawed plate's speed along "
            "its own ray, 12.7 mm pitch, 9.5 mm holes (the text's 9.6 mm; Table 1)",
            variants={"11.1 mm (text 10.9, report 10 %)": ang[11.1], "11.9 mm (text 11.7, report 16 %)": ang[11.9]},
            reason="the drop grows with the hole size, as in Fig. 8")
    if asked(ids, "porous.speed_rises_with_pitch"):
        pitch = {s.pitch_mm: _ratio(runs, s) for s in PITCH}
        out["porous.speed_rises_with_pitch"] = dict(
            computed=bool(pitch[6.4] < pitch[12.7] < pitch[25.4]),
            measure="v/v0 at theta = 0 at 44-48 % porosity for 6.4, 12.7 and 25.4 mm pitch (Table 1 rows 2, 7, 12)",
            measure_value={f"{p} mm": v for p, v in pitch.items()},
            note_if_false="the simulated speeds do not rise monotonically with the pitch at this porosity")
    if asked(ids, "porous.geomB_slower_than_A"):
        d_same = B_SAME_POROSITY
        geo = {"A 6.3 mm (19 %)": a127[6.3], "B 6.3 mm (22 %)": _ratio(runs, B63),
               f"B {d_same} mm (19 %)": _ratio(runs, B_SAME),
               "A 9.5 mm (44 %)": a127[9.5], "B 9.5 mm (51 %)": _ratio(runs, B95)}
        out["porous.geomB_slower_than_A"] = dict(
            computed=bool(geo[f"B {d_same} mm (19 %)"] < geo["A 6.3 mm (19 %)"]),
            measure=f"v/v0 at theta = 0, 12.7 mm pitch: A with 6.3 mm holes against B with {d_same} mm holes, the "
                    "same porosity by each array's own formula", measure_value=geo,
            variants={"same drill (6.3 mm)": bool(geo["B 6.3 mm (22 %)"] < geo["A 6.3 mm (19 %)"]),
                      "same drill (9.5 mm)": bool(geo["B 9.5 mm (51 %)"] < geo["A 9.5 mm (44 %)"])},
            note_if_false="geometry B is not slower than A here")
    if asked(ids, "porous.geomB_speed_rises_with_angle"):
        bang = {s.diameter_mm: {f"{th:g} deg": _ratio(runs, s, th) for th in ANGLES} for s in (B63, B95)}
        out["porous.geomB_speed_rises_with_angle"] = dict(
            computed=bool(all(v["30 deg"] > v["0 deg"] for v in bang.values())),
            measure="v/v0 along theta = 0, 15, 30 deg in geometry B, 12.7 mm pitch, 6.3 and 9.5 mm holes",
            measure_value=bang, note_if_false="the simulated B speeds do not rise from 0 to 30 deg")
    if asked(ids, "porous.saturated_slower_above_20"):
        wet = {s.diameter_mm: (_ratio(runs, s), a127[s.diameter_mm]) for s in WET}
        drop = {d: dry - w for d, (w, dry) in wet.items()}
        out["porous.saturated_slower_above_20"] = dict(
            computed=bool(abs(drop[6.3]) < 0.01 and drop[9.5] > 0.01 and drop[11.9] > 0.01),
            measure="v/v0 wet against dry at theta = 0, 12.7 mm pitch, 20, 44 and 69 % (6.3, 9.5, 11.9 mm holes); "
                    "the claim holds if they differ by < 1 % at 20 % and wet is > 1 % slower above",
            measure_value={f"{d} mm": {"wet": w, "dry": dry} for d, (w, dry) in wet.items()},
            note_if_false="in the simulation the water makes the plate faster, not slower: its pressure stiffens "
                          "the holes against the passing compression, while the leading front runs in the solid and "
                          "never feels the composite density the report invokes; the plexiglass sandwich is left out")
    if asked(ids, *ATTENUATION):
        out.update(_attenuation_rows(runs, ids))
    for key, row in out.items():
        row.setdefault("if_disagrees", next(c for k, c in CAUSES.items() if key.startswith(k)))
    return Part(out, runs, figures)


# why a Paper G figure can disagree: (class, what the plate model lacks or the text leaves open)
LINEAR = "a linear-elastic plate: no viscoelastic loss in Homalite, no damage at the ligaments"
CAUSES = {
    "porous.geomA_speed": ("physics missing", LINEAR + "; its leading front runs down the solid ligaments"),
    "porous.attenuation_": ("physics missing", "hole-array attenuation beyond scattering: " + LINEAR),
    "porous.saturated_": ("physics missing", "the wet plates: the water-filled holes and their plexiglass sandwich, "
                          "modelled only as an acoustic fill"),
    "porous.": ("measure", "where the plate's speed is read (the text gives the front, not its threshold)"),
    "homalite.plate_": ("measure", "where the plate's speed is read (the text gives the front, not its threshold)"),
}


def _attenuation_rows(runs, ids) -> dict[str, dict]:
    """The Table 4 rows asked, each holding all of Table 4 beside the report's and the orderings' checks."""
    t4 = {}
    for g, p, sat, eta, k in G.TABLE4:
        s = table4_spec(g, p, sat, eta)
        t4[f"{g} {p} {'wet' if sat else 'dry'} {eta} %"] = {"report": k, "granwave": _k_mm(runs, s),
                                                            "holes mm": s.diameter_mm}

    def kk(g, p, w, eta):
        return t4[f"{g} {p} {w} {eta} %"]

    checks = {}
    for label, pairs in {
            "A < B": [(("A", 25.4, "dry", 11), ("B", 25.4, "dry", 11)), (("A", 25.4, "dry", 20), ("B", 25.4, "dry", 20)),
                      (("A", 12.7, "dry", 20), ("B", 12.7, "dry", 20))],
            "dry < wet": [(("A", p, "dry", e), ("A", p, "wet", e)) for p in (25.4, 12.7) for e in (11, 20)],
            "falls with pitch": [(("A", 25.4, w, e), ("A", 12.7, w, e)) for w in ("dry", "wet") for e in (11, 20)]
            + [(("B", 25.4, "dry", 20), ("B", 12.7, "dry", 20))],
            "rises with porosity": [(("A", p, w, 11), ("A", p, w, 20)) for p in (25.4, 12.7) for w in ("dry", "wet")]
            + [(("B", 25.4, "dry", 11), ("B", 25.4, "dry", 20)), (("B", 12.7, "dry", 20), ("B", 12.7, "dry", 46))]}.items():
        checks[label] = {src: sum(kk(*lo)[src] < kk(*hi)[src] for lo, hi in pairs) for src in ("report", "granwave")}
        checks[label]["of"] = len(pairs)
    k0 = float(runs["unflawed"]["attenuation"]["k"] * 1e-3)
    common = dict(measure_value={"Table 4": t4, "ordering (pairs in order)": checks, "unflawed plate k": k0},
                  reason="a linear-elastic plate attenuates only by scattering at the holes; Homalite's own "
                         "(viscoelastic) loss is left out, and the unflawed plate's k (geometric spreading "
                         f"removed) is {k0:.4f}/mm. The ordering checks count, for each of the report's orderings, "
                         "how many Table 4 pairs obey it in the report and here")
    meas = ("k of N_max = N0 exp(-k y)/sqrt(y) (Paper G, Table 4): least-squares line of ln(N_max sqrt(y)) against "
            "y, N_max the peak fringe order on the rim of each hole below the charge over the whole run, read at the "
            f"rim (elements of a/{RIM_PER_RADIUS} there, a the hole radius; the porous default a/20 moves N_max by "
            "~1 % and k by ~2 %)")
    return {rid: dict(computed=kk(*row)["granwave"], measure=meas + f" ({kk(*row)['holes mm']} mm holes)", **common)
            for rid, row in ATTENUATION.items() if asked(ids, rid)}


def figures(runs: dict, folder) -> list[Path]:
    """Paper G, Figs. 5, 9, 11, 16 (isochromatics), 7/10/13/18 (speed vs porosity), 8/14 (angle), 20-23 (k)."""
    from matplotlib.figure import Figure

    from granwave.io.figures import save
    from granwave.photoelastic import camera

    if not runs:
        return []
    folder = Path(folder)
    drawn = {}
    # each figure whose plates ran
    for fig, spec, picks in (("fig05", A95, FIGURE_FRAMES), ("fig11", B95, FIGURE_FRAMES),
                             ("fig16", WET[1], (7, 10, 14))):
        if spec.name not in runs:
            continue
        fr = runs[spec.name]["frames"]
        f = Figure(figsize=(4 * len(picks), 5), dpi=90)
        for ax, k in zip(f.subplots(1, len(picks)), picks):
            ax.imshow(camera.to_rgb(fr[k - 1]), extent=np.array(fr[k - 1].extent) * 1e3)
            ax.set_title(f"frame {k}, t = {fr[k - 1].time * 1e6:.1f} us")
            ax.set_xlabel("x (mm)")
        f.suptitle(f"Paper G {fig.replace('fig0', 'Fig. ').replace('fig', 'Fig. ')}: {spec.name}")
        drawn[f"porous_{fig}_{spec.name}.png"] = f
    if all(spec.name in runs for spec in PITCH):
        f = Figure(figsize=(12, 5), dpi=90)
        for ax, spec in zip(f.subplots(1, 3), PITCH):
            fr = runs[spec.name]["frames"][9]
            ax.imshow(camera.to_rgb(fr), extent=np.array(fr.extent) * 1e3)
            ax.set_title(f"pitch {spec.pitch_mm} mm, t = {fr.time * 1e6:.1f} us")
        drawn["porous_fig09_pitches.png"] = f
    paths = save(drawn, folder)
    if A95.name in runs:
        paths += camera.save_sequence(runs[A95.name]["frames"], folder / "porous_A_12.7_9.5_frames")
    if not any(r["spec"].geometry for r in runs.values()):
        return paths            # no plate with holes: no speeds or attenuation to draw
    v0 = runs["unflawed"]["speeds"]
    f = Figure(figsize=(15, 4.5), dpi=90)
    a1, a2, a3 = f.subplots(1, 3)
    groups = {}
    for r in runs.values():
        s = r["spec"]
        if s.geometry is not None:
            groups.setdefault(f"{s.geometry} {s.pitch_mm} mm{' wet' if s.saturated else ''}", []).append(r)
    for label, rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r["porosity"])
        a1.plot([100 * r["porosity"] for r in rs], [r["speeds"][0.0] / v0[0.0] for r in rs], "o-", label=label)
        for r in rs:
            if label in ("A 12.7 mm", "B 12.7 mm"):
                a2.plot(ANGLES, [r["speeds"][t] / v0[t] for t in ANGLES], "o-",
                        label=f"{label}, {100 * r['porosity']:.0f} %")
    a1.set(xlabel="porosity (%)", ylabel="v / v0 (theta = 0)", title="Figs. 7, 10, 13, 18")
    a1.legend(fontsize=7)
    a2.set(xlabel="theta (deg)", ylabel="v / v0", title="Figs. 8, 14")
    a2.legend(fontsize=6)
    for r in runs.values():
        s = r["spec"]
        if s in {table4_spec(g, p, sat, e) for g, p, sat, e, _ in G.TABLE4[4:8]}:
            at = r["attenuation"]
            a3.semilogy(at["y"] * 1e3, at["n_max"] * np.sqrt(at["y"]) / (at["n_max"][0] * np.sqrt(at["y"][0])),
                        "o-", label=f"{s.name}: k = {at['k'] * 1e-3:.4f}/mm")
    a3.set(xlabel="y (mm)", ylabel="N_max sqrt(y), normalised", title="Figs. 20, 22 (A, 12.7 mm)")
    a3.legend(fontsize=7)
    f.tight_layout()
    return paths + save({"porous_speeds_attenuation.png": f}, folder)
