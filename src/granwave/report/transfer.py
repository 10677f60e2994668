"""The report's load-transfer study (Paper D): its coefficients, its worked example, and the hybrid predictor
set beside the full DEM on the report's packings.

Paper D compared its hybrid prediction with measured peak loads that the text
does not hold, so its mean errors are not reproduced; the hybrid against
granwave's full DEM on the same packing and parameter set stands beside them as
a variant, and says so.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from granwave import assembly as asm
from granwave.analysis import waves
from granwave.dem.deposition import random_packing
from granwave.dem.supports import frame_walls
from granwave.report import granular as G
from granwave.report.reproduce import Part, asked, measured_values
from granwave.transfer import calibration, predict, tables

EXAMPLE_AT = 65.0       # the worked example (Paper D, "NUMERICAL METHOD") interpolates C1 to theta1 = 65
LOADED = 0.05           # contacts below 5 % of the input peak are left out of the mean errors
FRICTIONAL = G.SENSITIVITY["tangential on"]   # granwave's frictional set: the report's, tangential loading on
SETS = {"report": G.REPORT, "frictional": FRICTIONAL}


def virtual_test(p: G.DemParameters) -> calibration.VirtualTest:
    """Paper D's isolated models run with the set ``p`` (:meth:`granular.DemParameters.virtual_test`)."""
    return p.virtual_test()


PACKINGS = ("chain", "hcp", "hhcp", "random")


def packings(names=PACKINGS) -> dict:
    """The packings of Paper D, Figs. 12-15 (chain, HCP, HHCP, random; those of ``names``), each with its supports.

    The random packing is a deposit of equal one-inch disks (Paper D's discs): its
    contacts then meet at the angles its isolated models can be built at.
    """
    def supported(a):
        return a, frame_walls(a)
    make = {"chain": lambda: (asm.chain(16), []), "hcp": lambda: supported(asm.hcp(10, 11)),
            "hhcp": lambda: supported(asm.hhcp(9, 11)),
            "random": lambda: supported(random_packing(120, width=10 * G.D, polydispersity=0.0, seed=0))}
    return {name: make[name]() for name in names}


def hybrid_peak(hybrid: predict.Prediction, a: int, b: int) -> float:
    """The hybrid's peak of a contact; 0 for disks that only meet in the DEM (a gap that closes under the wave)."""
    try:
        return hybrid.peak(a, b)
    except KeyError:
        return 0.0


def input_scale(hybrid: predict.Prediction, dem, source: int) -> float:
    """Paper D's input P_1 is the first contact's measured load, not the charge's: the factor that makes the
    hybrid's loads on the charge disk's contacts those of the DEM (their mean ratio)."""
    charge = [(int(x), int(y)) for x, y in dem.peak_pairs if source in (int(x), int(y))]
    return float(np.mean([dem.peak(x, y)[0] / hybrid_peak(hybrid, x, y) for x, y in charge
                          if hybrid_peak(hybrid, x, y) > 0]))


def mean_error(hybrid: predict.Prediction, dem, source: int, input_peak: float) -> float:
    """Mean |hybrid - DEM| / DEM over the contacts the DEM loads above 5 % of the input, the charge's excluded
    (they are the inputs, see :func:`input_scale`)."""
    scale = input_scale(hybrid, dem, source)
    errs = []
    for (x, y), f in zip(dem.peak_pairs, dem.peak_normal):
        if f >= LOADED * input_peak and source not in (int(x), int(y)):
            errs.append(abs(scale * hybrid_peak(hybrid, int(x), int(y)) - f) / f)
    return float(np.mean(errs))


def dem_arrival(dem, input_peak: float) -> dict[int, float]:
    """Each disk's arrival in the DEM: the first time one of its contacts reaches 5 % of the input peak."""
    out: dict[int, float] = {}
    level = LOADED * input_peak
    for (x, y), f in zip(dem.peak_pairs, dem.peak_normal):
        if f < level:
            continue
        t = waves.arrival_time(dem.contact_time, dem.history(int(x), int(y)), level / f)
        for d in (int(x), int(y)):
            out[d] = min(out.get(d, np.inf), t)
    return out


def error_by_cause(hybrid: predict.Prediction, dem, source: int, input_peak: float) -> dict[str, float]:
    """Where the hybrid departs from the DEM, contact by contact, each in one group:

    * ``closed in the DEM only`` -- the hybrid has no such contact (a gap the wave closes);
    * ``arrival order differs`` -- the DEM loads the contact's two disks in the other order (or the hybrid
      reaches them together), so the hybrid feeds it from the wrong side: the constant-speed assumption;
    * ``one input`` -- the feeding disk has one input: a transfer coefficient alone;
    * ``several inputs`` -- superposition of peaks (Paper D, Fig. 7).

    Each group's mean |hybrid - DEM| / DEM and its number of contacts.
    """
    arrival = dict(zip(map(int, hybrid.disk_ids), hybrid.arrival))
    tol = 1e-9 * max(t for t in arrival.values() if np.isfinite(t))
    inputs = {d: 0 for d in arrival}
    for x, y in hybrid.pairs:
        x, y = int(x), int(y)
        if arrival[x] < arrival[y] - tol:
            inputs[y] += 1
        elif arrival[y] < arrival[x] - tol:
            inputs[x] += 1
    seen = dem_arrival(dem, input_peak)
    scale = input_scale(hybrid, dem, source)
    groups: dict[str, list] = {"closed in the DEM only": [], "arrival order differs": [], "one input": [],
                               "several inputs": []}
    for (x, y), f in zip(dem.peak_pairs, dem.peak_normal):
        x, y = int(x), int(y)
        if f < LOADED * input_peak or source in (x, y):
            continue
        try:
            h = hybrid.peak(x, y)
        except KeyError:                   # the hybrid predicts nothing there: an error of 100 %
            groups["closed in the DEM only"].append(1.0)
            continue
        err = abs(scale * h - f) / f
        if abs(arrival[x] - arrival[y]) <= tol or (arrival[x] < arrival[y]) != (seen[x] < seen[y]):
            groups["arrival order differs"].append(err)
            continue
        feeder = x if arrival[x] < arrival[y] else y
        groups["one input" if inputs[feeder] <= 1 else "several inputs"].append(err)
    return {k: (float(np.mean(v)) if v else None) for k, v in groups.items()} | \
        {f"contacts, {k}": len(v) for k, v in groups.items()}


def bias(hybrid: predict.Prediction, dem, source: int, input_peak: float) -> float:
    """Mean (hybrid - DEM) / DEM over the contacts of :func:`mean_error`: > 0 where the hybrid overpredicts."""
    scale = input_scale(hybrid, dem, source)
    return float(np.mean([(scale * hybrid_peak(hybrid, int(x), int(y)) - f) / f
                          for (x, y), f in zip(dem.peak_pairs, dem.peak_normal)
                          if f >= LOADED * input_peak and source not in (int(x), int(y))]))


def stated_pulse_curve(speed: float) -> calibration.PulseCurve:
    """Paper F's durations: Paper E's 110 us at a chain contact (theta = 0 to 15), twice that at 75 degrees
    (Paper F: "the wavelength almost doubles as the contact angle increases from 15 to 75 degrees"), linear
    between; the text gives no more of Fig. 12."""
    m = measured_values()
    d0 = m["chain.pulse_duration"]
    return calibration.PulseCurve(np.array([0.0, 15.0, 75.0]),
                                  np.array([d0, d0, d0 * m["branch.duration_ratio_15_to_75"]]), speed)


def needed_angles(a, source: int, arrival: str = "path") -> list[tuple[float, float, float]]:
    """The distinct (theta1, theta2, theta3) of every disk and input contact the wave meets, to 1 degree."""
    seen = set()

    def probe(j, t1, t2, t3):
        t = np.broadcast_arrays(np.asarray(j), np.asarray(t1, float), np.asarray(t2, float), np.asarray(t3, float))
        seen.update(zip(*(np.round(x.ravel(), 0) for x in t[1:])))
        return np.zeros(t[0].shape)
    predict.predict(a, source, 1.0, probe, arrival=arrival)
    return sorted(seen)


def on_demand_table(p: G.DemParameters, a, source: int, arrival: str = "path") -> tables.CoefficientTable:
    """A virtual calibration of exactly the angle triples this packing needs, each run as its own Paper D model."""
    test = virtual_test(p)
    rows = []
    for t in needed_angles(a, source, arrival):
        for j, c in calibration.measure(test, *t).items():
            rows.append((j, *t, c))
    return tables.CoefficientTable(rows, source="granwave DEM, Paper D models at this packing's angles",
                                   parameters=test.parameters())


def rounded(table: tables.CoefficientTable):
    """The table's coefficient at angles rounded to the degree its points were measured at."""
    return lambda j, t1, t2, t3: table.coefficient(j, *(np.round(np.asarray(t, float), 0) for t in (t1, t2, t3)))


def _share(x) -> str:
    return "—" if x is None else f"{x:.0%}"


def reproduce(progress=None, ids=None) -> Part:
    """The `transfer.` figures: the worked example, and the hybrid against the full DEM; of ``ids`` only
    (None: every one), each packing run only for its own id.

    Each packing's mean error is the report set's, with Paper D's superposition
    of peaks; its variants are the same hybrid with the stated coefficients, with
    superposition in time (durations from the DEM's own two-contact models, or
    Paper F's), arrival by straight-line distance instead of path length, and the
    frictional set's hybrid against the frictional DEM.
    """
    out: dict[str, dict] = {}
    tests = {name: q.virtual_test() for name, q in SETS.items()}
    if asked(ids, "transfer.lagrange_example"):
        points = [c for c in tables.STATED if "interpolation point" in c.source]
        v = tables.lagrange(EXAMPLE_AT, [c.theta1 for c in points], [c.value for c in points])
        notes = tables.consistency_check(tables.stated_table())
        beside = {f"C{c.j}({c.theta1:g}, {c.theta2:g}, {c.theta3:g})": {"stated": c.value} | {
            f"DEM, {name} set": calibration.measure(test, c.theta1, c.theta2, c.theta3)[c.j]
            for name, test in tests.items()} for c in tables.STATED}
        out["transfer.lagrange_example"] = dict(
            computed=float(v), kind="arithmetic", why="Lagrange interpolation of three of the report's own numbers",
            measure="3-point Lagrange interpolation of the three stated C1 values at "
            f"{EXAMPLE_AT:g} degrees; the value holds each stated coefficient beside the DEM's on the isolated "
            "Paper D model, report and frictional sets", measure_value=beside, reason="; ".join(notes))
    sets = packings([name for name in PACKINGS if asked(ids, f"transfer.{name}_mean_error")])
    if not sets:
        return Part(out)
    curve = calibration.pulse_curve(tests["report"])
    timing = {"time superposition, DEM durations": curve, "time superposition, Paper F durations":
              stated_pulse_curve(curve.speed)}
    drawn = {}
    for k, (name, (a, walls)) in enumerate(sets.items()):
        src = a.tags["charge"][0]
        runs = {}
        for set_name, q in SETS.items():
            dem = G.run(a, q, walls=walls)
            table = rounded(on_demand_table(q, a, src))
            runs[set_name] = (dem, predict.predict(a, src, q.peak, table), table)
        dem, hybrid, table = runs["report"]
        p = G.REPORT
        err = mean_error(hybrid, dem, src, p.peak)
        drawn[name] = (dem, SimpleNamespace(assembly=a, peak_pairs=hybrid.pairs,
                                            peak_normal=input_scale(hybrid, dem, src) * hybrid.peaks))
        variants = {"hybrid vs DEM, report set": err}
        try:
            stated = predict.predict(a, src, p.peak, tables.stated_table().coefficient)
            variants["stated coefficients"] = mean_error(stated, dem, src, p.peak)
        except ValueError:
            variants["stated coefficients"] = None     # the text states too few coefficients for this packing
        for label, c in timing.items():
            timed = predict.predict(a, src, p.peak, table, speed=c.speed, superpose="time", duration=c)
            variants[label] = mean_error(timed, dem, src, p.peak)
        straight = rounded(on_demand_table(p, a, src, arrival="straight"))
        variants["straight-line arrival"] = mean_error(
            predict.predict(a, src, p.peak, straight, arrival="straight"), dem, src, p.peak)
        f_dem, f_hybrid, _ = runs["frictional"]
        variants["frictional set"] = mean_error(f_hybrid, f_dem, src, p.peak)
        split = error_by_cause(hybrid, dem, src, p.peak)
        f_split = error_by_cause(f_hybrid, f_dem, src, p.peak)
        out[f"transfer.{name}_mean_error"] = dict(
            computed=None, status="not_reproduced", variants=variants,
            measure_value=split | {"bias (hybrid - DEM) / DEM": bias(hybrid, dem, src, p.peak),
                                   "frictional set": f_split},
            measure="mean |hybrid - DEM| / DEM over the contacts the DEM loads above "
                    f"{LOADED:.0%} of the input, the hybrid started from the DEM's loads on the charge "
                    "disk's contacts (Paper D's P_1); its coefficients come from the DEM itself, each "
                    "angle triple run as an isolated Paper D model",
            reason="Paper D compares the hybrid with the experiment ('the comparison of numerical and "
                   "experimental peak contact loads', line ~816), whose per-contact loads the text does not hold. "
                   f"Against granwave's full DEM instead (a variant) the hybrid errs {err:.1%}; by cause: "
                   + _causes(split) +
                   f"; superposition in time gives {variants['time superposition, DEM durations']:.0%}, "
                   f"tangential loading on (frictional set) {variants['frictional set']:.0%}")
        if progress:
            progress(k + 1, len(sets))
    return Part(out, drawn, figures)


def _causes(split: dict) -> str:
    return ", ".join(f"{k} {_share(split[k])} ({split['contacts, ' + k]} contacts)"
                     for k in ("one input", "several inputs", "arrival order differs", "closed in the DEM only"))


def figures(drawn: dict, folder) -> list:
    """Paper D, Figs. 12-15: the hybrid's and the DEM's peak at each contact, drawn on the assembly."""
    from granwave.analysis import figures as F
    from granwave.io.figures import save

    return save({f"transfer_{name}_{label.lower()}.png": F.peaks_on_assembly(
        res, G.REPORT.peak, title=f"{name}: peak load / input, {label} (report set)")
        for name, (dem, hybrid) in drawn.items()
        for label, res in (("DEM", dem), ("hybrid", hybrid))}, folder)
