"""The photograph pipeline beside pepe's (pepe-granular), on the same camera pictures, in one run.

    python3 -m venv /tmp/pepe-venv && /tmp/pepe-venv/bin/pip install -e ".[bench-pepe]"
    /tmp/pepe-venv/bin/python benchmarks/photograph_vs_pepe.py --json photo_pepe.json

The pictures are those of ``benchmarks/photograph_pipeline.py``: a DEM frame mid-pulse
drawn by the camera as a colour JPEG (blur 0.7 px, lighting falling 20 % across,
noise 0.02 of full scale, quality 92): the 20-disk packing at 25 px mean radius
and the 30-disk packing at 60 px.  On each:

- granwave: ``network.solve_photograph(..., dynamic=True)`` (detection, contacts,
  single-disk fits, joint solve), 2 threads.
- pepe: ``pepe.tracking.houghCircle`` on the red channel (uint8, the radius range
  granwave is given), then ``pepe.analysis.initialForceSolve`` (contacts and
  G^2 starts) on the green channel, then ``pepe.analysis.forceOptimize`` disk by
  disk (its defaults: Nelder-Mead through lmfit, 300 evaluations, force-balance
  penalty), with the forces and contacts it was started with kept
  (``allowAddForces=False, allowRemoveForces=False``) so that each fitted force can
  be matched to a DEM contact.  The contact and G^2 masks are scaled with the
  disks (``contactPadding`` 0.15 R, ``contactMaskRadius`` 0.25 R, as pepe's
  docstring advises); pepe's forces are in units of ``FORCE_UNIT`` newtons with
  ``fSigma`` = f_sigma / FORCE_UNIT so that its default bounds (0, 5) and tolerances
  apply (its model depends on F / fSigma only).  pepe has no lighting correction
  and no dynamic model; it sees the raw green channel.  pepe's detection is
  called with ``edgeDetection=None``: with its default (``'laplacian'``, which
  binarises the image to 0/1) and the default Canny threshold 70 it finds no disk
  at all in these pictures.  On the 30-disk picture pepe optimises only
  ``--pepe-max-disks`` disks (default 12), those its G^2 starts load most: it
  takes tens of seconds a disk there.  ``cpu_s`` is process CPU time, less
  sensitive than wall time to a shared machine's load.

A contact's normal force for pepe is f cos(alpha), the mean of the two disks'
estimates when both disks saw it.  Errors are scored as in the pipeline
benchmark: contacts loaded above 10 % of the largest DEM force.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import photograph_pipeline as pp  # noqa: E402

from granwave.materials import HOMALITE_100 as H  # noqa: E402
from granwave.photoelastic import camera, detect, network  # noqa: E402

FORCE_UNIT = 100.0        # N per pepe force unit


def pepe_forces(scene, centres_yx, radii, fits, true_px):
    """DEM id pair -> pepe's normal force (N), each contact matched by its direction to a DEM neighbour."""
    idx, _ = pp.match_disks(centres_yx[:, ::-1], true_px, 0.5 * float(np.median(radii)))
    ids = scene.a.ids
    pos = {int(ids[k]): true_px[k] for k in range(scene.a.n)}
    neighbours = {}
    for p in scene.forces:
        i, j = tuple(p)
        neighbours.setdefault(i, []).append(j)
        neighbours.setdefault(j, []).append(i)
    seen: dict[frozenset, list[float]] = {}
    for d, (f, beta, alpha) in enumerate(fits):
        if idx[d] < 0 or f is None:
            continue
        me = int(ids[idx[d]])
        for fk, bk, ak in zip(f, beta, alpha):
            dy, dx = np.cos(bk), np.sin(bk)          # pepe: centres [y, x], beta = atan2(dx, dy)
            best, best_j = 0.35, None
            for j in neighbours.get(me, []):
                v = pos[j] - pos[me]
                ang = abs(np.angle(complex(dx, dy) / complex(v[0], v[1])))
                if ang < best:
                    best, best_j = ang, j
            if best_j is not None:
                seen.setdefault(frozenset((me, best_j)), []).append(float(fk * np.cos(ak)) * FORCE_UNIT)
    return {p: float(np.mean(v)) for p, v in seen.items()}


def _warm_pepe():
    from pepe.simulate import genSyntheticResponse
    from pepe.analysis import forceOptimize
    f, a, b = np.array([1.0, 1.0]), np.zeros(2), np.array([0.0, np.pi])
    img = genSyntheticResponse(f, a, b, 1.0, 20.0, 2000.0, False, (45, 45), np.array([22.0, 22.0]))
    forceOptimize(f, b, a, 20.0, np.array([22.0, 22.0]), img, 1.0, 2000.0, False, maxEvals=5,
                  allowAddForces=False, allowRemoveForces=False)


def run_pepe(scene, photo, ppm, true_px, radius_px, max_disks=None, use_tolerance=True, brightfield=False):
    from pepe.analysis import forceOptimize, initialForceSolve
    from pepe.tracking import houghCircle
    red = np.ascontiguousarray(photo[..., 0])
    green = detect.channel(photo, "green")
    lo, hi = scene.radius_range(ppm)
    c0 = time.process_time()
    t0 = time.perf_counter()
    centres, radii = houghCircle(red, (int(np.floor(lo)), int(np.ceil(hi))), edgeDetection=None)
    t_detect = time.perf_counter() - t0
    out = {"detect_s": t_detect, "detected": int(len(radii))}
    if not len(radii):
        out["failed"] = "houghCircle found no disks"
        return out
    centres = np.asarray(centres, float)
    radii = np.asarray(radii, float)
    fsig = H.fringe_value / FORCE_UNIT
    r_med = float(np.median(radii))
    t0 = time.perf_counter()
    f0, a0, b0 = initialForceSolve(green, centres, radii, fsig, ppm, contactPadding=0.15 * r_med,
                                   contactMaskRadius=0.25 * r_med, brightfield=brightfield)
    t_init = time.perf_counter() - t0
    fits, per_disk, errors = [], [], []
    load = np.array([float(np.sum(f)) if len(f) else 0.0 for f in f0])
    chosen = set(np.argsort(-load)[:max_disks].tolist()) if max_disks else set(range(len(radii)))
    for d in range(len(radii)):
        if len(b0[d]) == 0 or d not in chosen:
            fits.append((None, None, None))
            continue
        guess = np.clip(np.asarray(f0[d], float), 0.01, 5.0)
        t1 = time.perf_counter()
        try:
            res = forceOptimize(guess, np.asarray(b0[d], float), np.asarray(a0[d], float), radii[d], centres[d],
                                green, fsig, ppm, brightfield, allowAddForces=False, allowRemoveForces=False,
                                contactMaskRadius=0.25 * r_med, useTolerance=use_tolerance)
            fits.append((np.asarray(res[0]), np.asarray(res[1]), np.asarray(res[2])))
        except Exception as exc:  # noqa: BLE001 -- report what pepe raised and carry on
            errors.append(f"disk {d}: {exc!r}")
            fits.append((None, None, None))
        per_disk.append(time.perf_counter() - t1)
    out |= {"initial_solve_s": t_init, "optimize_s_per_disk": float(np.mean(per_disk)) if per_disk else None,
            "optimize_s_total": float(np.sum(per_disk)), "disks_optimized": len(per_disk), "errors": errors[:5]}
    out["total_s"] = t_detect + t_init + out["optimize_s_total"]
    out["cpu_s"] = time.process_time() - c0
    got = pepe_forces(scene, centres, radii, fits, true_px)
    out |= pp.score(scene, centres[:, ::-1], true_px, radius_px, got)
    out["contacts_found"] = len(got)
    return out


def run_granwave(scene, photo, ppm, true_px, radius_px):
    particles, fringe = detect.channel(photo, "red"), detect.channel(photo, "green")
    c0 = time.process_time()
    t0 = time.perf_counter()
    disks = detect.detect_disks(particles, scene.radius_range(ppm))
    t1 = time.perf_counter()
    net = network.solve_photograph(particles, fringe, None, scene.optics(ppm), disks=disks, dynamic=True)
    t2 = time.perf_counter()
    cpu = time.process_time() - c0
    n_fit = int(net.fitted.sum())
    out = {"detect_s": t1 - t0, "total_s": t2 - t0, "cpu_s": cpu, "disks_solved": n_fit, "s_per_disk": (t2 - t0) / max(n_fit, 1),
           "contacts_found": int(net.contacts.n)}
    out |= pp.score(scene, net.disks.centres, true_px, radius_px, pp.granwave_forces(scene, net, true_px))
    return out


class Photograph:
    """A test photograph of tests/data/photographs as ``run_pepe`` and ``photograph_pipeline.score`` take a scene:
    its truth's disk-disk contact forces keyed by truth disk ids, and the solve-image inputs of its README."""

    ARGS = {"family_a": ((40.0, 70.0), 0.9), "family_b": ((38.0, 64.0), 0.8)}

    def __init__(self, family: str):
        from types import SimpleNamespace
        self.family = family
        self.folder = Path(__file__).resolve().parent.parent / "tests" / "data" / "photographs" / family
        self.truth = t = json.loads((self.folder / "truth.json").read_text())
        self.range, self.blur = self.ARGS[family]
        self.seen = sum(d["visible_fraction"] >= 0.25 for d in t["disks"])     # score's "missed" counts the rest too
        self.a = SimpleNamespace(ids=np.arange(len(t["disks"])), n=len(t["disks"]))
        self.true_px = np.array([d["centre_px"] for d in t["disks"]])
        self.forces = {frozenset((c["a"], c["b"])): c["normal_N"] for c in t["contacts"] if isinstance(c["b"], int)}
        self.optics = network.Optics(1 / t["pixel_size_m"], t["thickness_m"], t["fringe_value_N_per_m"],
                                     t["youngs_Pa"], t["poisson"], t["density_kg_per_m3"], t["field"], self.blur)

    def radius_range(self, ppm):
        return self.range

    def loaded(self, frac: float = 0.1) -> dict:
        top = max(self.forces.values())
        return {p: f for p, f in self.forces.items() if f > frac * top}


def photographs(families, repeat: int, max_disks: int | None, use_tolerance: bool) -> list[dict]:
    """granwave and pepe on the photographs granwave did not draw, ``repeat`` times each: wall and CPU seconds
    (median, min, max) and the median normal-force error of the disk-disk contacts above a tenth of the largest."""
    rows = []
    for fam in families:
        ph = Photograph(fam)
        photo = detect.read_image(ph.folder / "photo.png", "raw")
        photo8 = np.round(photo * 255).astype(np.uint8)
        r_med = float(np.median([d["radius_px"] for d in ph.truth["disks"]]))
        row = {"family": fam, "field": ph.truth["field"], "image": list(photo.shape[:2]), "disks_seen": ph.seen}
        for who in ("granwave", "pepe"):
            runs = []
            for _ in range(repeat):
                if who == "granwave":
                    c0, t0 = time.process_time(), time.perf_counter()
                    net = network.solve_photograph(detect.channel(photo, "red"), detect.channel(photo, "green"),
                                                   ph.range, ph.optics)
                    res = {"total_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                           "disks_solved": int(net.fitted.sum())}
                    res |= pp.score(ph, net.disks.centres, ph.true_px, r_med, pp.granwave_forces(ph, net, ph.true_px))
                else:
                    res = run_pepe(ph, photo8, ph.optics.px_per_m, ph.true_px, r_med, max_disks, use_tolerance,
                                   brightfield=ph.truth["field"] == "light")
                runs.append(res)
                print(f"{fam} {who}: " + ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                                                   for k, v in res.items() if k != "errors"), flush=True)
            wall = np.array([r.get("total_s", np.nan) for r in runs])
            cpu = np.array([r.get("cpu_s", np.nan) for r in runs])
            row[who] = runs[-1] | {"wall_s_median": float(np.median(wall)), "wall_s_min": float(wall.min()),
                                   "wall_s_max": float(wall.max()), "cpu_s_median": float(np.median(cpu)),
                                   "cpu_s_min": float(cpu.min()), "cpu_s_max": float(cpu.max()), "runs": len(runs)}
        rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json")
    ap.add_argument("--cases", default="20x25,30x60", help="comma list of DISKSxRADIUS_PX")
    ap.add_argument("--noise", type=float, default=0.02)
    ap.add_argument("--pepe-no-tolerance", action="store_true",
                    help="forceOptimize(useTolerance=False): do not keep each force within forceTolerance (0.5 "
                         "units) of its G^2 start")
    ap.add_argument("--pepe-max-disks", type=int, default=12,
                    help="on the 30-disk picture pepe optimises only this many disks, those its G^2 starts load most "
                         "(pepe takes tens of seconds a disk there); 0 for all")
    ap.add_argument("--photographs", default="",
                    help="comma list of tests/data/photographs families (family_a,family_b) to run instead of the "
                         "camera's pictures")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each code on each photograph")
    args = ap.parse_args()
    import pepe  # noqa: F401  (fail early, with pip's name for it)
    from importlib.metadata import version
    if args.photographs:
        _warm_pepe()
        out = {"pepe_version": version("pepe-granular"), "force_unit_N": FORCE_UNIT, "load_start": os.getloadavg(),
               "pepe_max_disks": args.pepe_max_disks or None,
               "photographs": photographs(args.photographs.split(","), args.repeat, args.pepe_max_disks or None,
                                          not args.pepe_no_tolerance), "load_end": os.getloadavg()}
        print(json.dumps(out, indent=1))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(out, fh, indent=1)
        return
    out = {"pepe_version": version("pepe-granular"), "noise": args.noise,
           "pepe_use_tolerance": not args.pepe_no_tolerance, "camera": pp.CAMERA,
           "force_unit_N": FORCE_UNIT, "load_start": os.getloadavg(), "cases": []}
    scenes = {20: dict(n=20, width_in=5.0, seed=2), 30: dict(n=30, width_in=6.0, seed=3)}
    for case in args.cases.split(","):
        n, r = (float(x) for x in case.split("x"))
        scene = pp.Scene(**scenes[int(n)])
        ppm = scene.ppm_for(r)
        fr, true_px = scene.render(ppm)
        photo = camera.photograph(fr, noise=args.noise, seed=1, **pp.CAMERA)
        row = {"disks": scene.a.n, "radius_px": r, "image": list(photo.shape[:2]),
               "largest_dem_force_N": max(scene.forces.values())}
        if not out["cases"]:                                                # warm-up: numba compiles, both codes
            run_granwave(scene, photo, ppm, true_px, r)
            _warm_pepe()
        row["granwave"] = run_granwave(scene, photo, ppm, true_px, r)
        cap = args.pepe_max_disks if scene.a.n > 20 else None
        row["pepe"] = run_pepe(scene, photo, ppm, true_px, r, cap, not args.pepe_no_tolerance)
        row["pepe"]["max_disks_optimized"] = cap
        row["load"] = os.getloadavg()[0]
        out["cases"].append(row)
        for who in ("granwave", "pepe"):
            s = row[who]
            print(f"{int(n)} disks, {r:g} px, {who}: " + ", ".join(
                f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in s.items()), flush=True)
    out["load_end"] = os.getloadavg()
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
