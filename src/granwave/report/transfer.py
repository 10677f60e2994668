"""The report's load-transfer study (Paper D): its coefficients, its worked example, and the hybrid predictor
set beside the full DEM on the report's packings.

Paper D compared its hybrid prediction with measured peak loads that the text
does not hold, so the mean errors here compare the hybrid with granwave's full
DEM on the same packing and the same parameter set instead, and say so.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from granwave import assembly as asm
from granwave.dem.deposition import random_packing
from granwave.dem.supports import frame_walls
from granwave.report import granular as G
from granwave.transfer import calibration, predict, tables

EXAMPLE_AT = 65.0       # the worked example (Paper D, "NUMERICAL METHOD") interpolates C1 to theta1 = 65
LOADED = 0.05           # contacts below 5 % of the input peak are left out of the mean errors


def virtual_test(p: G.DemParameters) -> calibration.VirtualTest:
    return calibration.VirtualTest(p.contact_law(), p.peak, p.pulse_duration, p.pulse_shape, p.dt)


def packings() -> dict:
    """The packings of Paper D, Figs. 12-15: chain, HCP, HHCP, random; each with its supports.

    The random packing is a deposit of equal one-inch disks (Paper D's discs): its
    contacts then meet at the angles its isolated models can be built at.
    """
    chain = asm.chain(16)
    hcp = asm.hcp(10, 11)
    hhcp = asm.hhcp(9, 11)
    rnd = random_packing(120, width=10 * G.D, polydispersity=0.0, seed=0)
    return {"chain": (chain, []), "hcp": (hcp, frame_walls(hcp)), "hhcp": (hhcp, frame_walls(hhcp)),
            "random": (rnd, frame_walls(rnd))}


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


def error_by_inputs(hybrid: predict.Prediction, dem, source: int, input_peak: float) -> dict[str, float]:
    """Where the hybrid departs from the DEM: the mean error of the contacts leaving a disk with one input
    (a transfer coefficient alone) and with several (superposition, Fig. 7), and of contacts the DEM alone
    closes (arrival order and geometry the hybrid cannot see)."""
    arrival = dict(zip(map(int, hybrid.disk_ids), hybrid.arrival))
    tol = 1e-9 * max(t for t in arrival.values() if np.isfinite(t))
    inputs = {d: 0 for d in arrival}
    for x, y in hybrid.pairs:
        x, y = int(x), int(y)
        if arrival[x] < arrival[y] - tol:
            inputs[y] += 1
        elif arrival[y] < arrival[x] - tol:
            inputs[x] += 1
    scale = input_scale(hybrid, dem, source)
    groups: dict[str, list] = {"one input": [], "several inputs": [], "closed in the DEM only": []}
    for (x, y), f in zip(dem.peak_pairs, dem.peak_normal):
        x, y = int(x), int(y)
        if f < LOADED * input_peak or source in (x, y):
            continue
        try:
            h = hybrid.peak(x, y)
        except KeyError:                   # the hybrid predicts nothing there: an error of 100 %
            groups["closed in the DEM only"].append(1.0)
            continue
        feeder = x if arrival[x] <= arrival[y] else y
        groups["one input" if inputs[feeder] <= 1 else "several inputs"].append(abs(scale * h - f) / f)
    return {k: (float(np.mean(v)) if v else None) for k, v in groups.items()} | \
        {f"contacts, {k}": len(v) for k, v in groups.items()}


def needed_angles(a, source: int) -> list[tuple[float, float, float]]:
    """The distinct (theta1, theta2, theta3) of every disk and input contact the wave meets, to 1 degree."""
    seen = set()

    def probe(j, t1, t2, t3):
        t = np.broadcast_arrays(np.asarray(j), np.asarray(t1, float), np.asarray(t2, float), np.asarray(t3, float))
        seen.update(zip(*(np.round(x.ravel(), 0) for x in t[1:])))
        return np.zeros(t[0].shape)
    predict.predict(a, source, 1.0, probe)
    return sorted(seen)


def on_demand_table(p: G.DemParameters, a, source: int) -> tables.CoefficientTable:
    """A virtual calibration of exactly the angle triples this packing needs, each run as its own Paper D model."""
    test = virtual_test(p)
    rows = []
    for t in needed_angles(a, source):
        for j, c in calibration.measure(test, *t).items():
            rows.append((j, *t, c))
    return tables.CoefficientTable(rows, source="granwave DEM, Paper D models at this packing's angles",
                                   parameters=test.parameters())


def rounded(table: tables.CoefficientTable):
    """The table's coefficient at angles rounded to the degree its points were measured at."""
    return lambda j, t1, t2, t3: table.coefficient(j, *(np.round(np.asarray(t, float), 0) for t in (t1, t2, t3)))


def _share(x) -> str:
    return "—" if x is None else f"{x:.0%}"


def reproduce(progress=None) -> dict[str, dict]:
    """The `transfer.` figures: the worked example, and the hybrid against the full DEM (report set)."""
    out: dict[str, dict] = {}
    points = [c for c in tables.STATED if "interpolation point" in c.source]
    v = tables.lagrange(EXAMPLE_AT, [c.theta1 for c in points], [c.value for c in points])
    notes = tables.consistency_check(tables.stated_table())
    test = virtual_test(G.REPORT)
    beside = {f"C{c.j}({c.theta1:g}, {c.theta2:g}, {c.theta3:g})": {
        "stated": c.value, "DEM": calibration.measure(test, c.theta1, c.theta2, c.theta3)[c.j]}
        for c in tables.STATED}
    out["transfer.lagrange_example"] = dict(
        computed=float(v), measure="3-point Lagrange interpolation of the three stated C1 values at "
        f"{EXAMPLE_AT:g} degrees; the value holds each stated coefficient beside the report set's DEM on the "
        "isolated Paper D model", measure_value=beside, reason="; ".join(notes))
    p = G.REPORT
    sets = packings()
    drawn = {}
    for k, (name, (a, walls)) in enumerate(sets.items()):
        key = f"transfer.{name}_mean_error"
        src = a.tags["charge"][0]
        dem = G.run(a, p, walls=walls)
        table = on_demand_table(p, a, src)
        hybrid = predict.predict(a, src, p.peak, rounded(table))
        err = mean_error(hybrid, dem, src, p.peak)
        drawn[name] = (dem, SimpleNamespace(assembly=a, peak_pairs=hybrid.pairs,
                                            peak_normal=input_scale(hybrid, dem, src) * hybrid.peaks))
        variants = {"report": err}
        try:
            stated = predict.predict(a, src, p.peak, tables.stated_table().coefficient)
            variants["stated coefficients"] = mean_error(stated, dem, src, p.peak)
        except ValueError:
            variants["stated coefficients"] = None     # the text states too few coefficients for this packing
        split = error_by_inputs(hybrid, dem, src, p.peak)
        out[key] = dict(computed=err, variants=variants, measure_value=split,
                        measure="mean |hybrid - DEM| / DEM over the contacts the DEM loads above "
                                f"{LOADED:.0%} of the input, the hybrid started from the DEM's loads on the charge "
                                "disk's contacts (Paper D's P_1); its coefficients come from the DEM itself, each "
                                "angle triple run as an isolated Paper D model",
                        reason="against granwave's full DEM on the same packing and parameter set, not against "
                               "the experiment, whose per-contact loads the text does not hold. Out of disks with "
                               "one input the hybrid errs by " + _share(split["one input"]) + ", out of disks "
                               "with several (superposition of peaks) by " + _share(split["several inputs"]))
        if progress:
            progress(k + 1, len(sets))
    out["_transfer_figures"] = drawn
    return out


def figures(extras: dict, folder) -> list:
    """Paper D, Figs. 12-15: the hybrid's and the DEM's peak at each contact, drawn on the assembly."""
    from pathlib import Path

    from granwave.analysis import figures as F

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, (dem, hybrid) in extras.get("_transfer_figures", {}).items():
        for label, res in (("DEM", dem), ("hybrid", hybrid)):
            paths.append(F.peaks_on_assembly(res, folder / f"transfer_{name}_{label.lower()}.png", G.REPORT.peak,
                                             title=f"{name}: peak load / input, {label} (report set)"))
    return paths
