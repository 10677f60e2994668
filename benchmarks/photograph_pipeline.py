"""Round-trip error and speed of the whole photograph-to-force-network pipeline (``network.solve_photograph``).

    python benchmarks/photograph_pipeline.py --json photo.json
    python benchmarks/photograph_pipeline.py --quick            # one noise level, one radius, one timing run

The scene, as in ``tests/photoelastic/test_network.py``: a DEM packing made by gravity deposition
(``dem.deposition.random_packing``, diameters +-20 %, no walls drawn), a 1 kN
triangular pulse of 60 us on the charge, and the frame at 100 us, when the pulse
has left the charge disk and the disks accelerate.  The camera draws it
(``camera.render_forces``) and ``camera.photograph`` makes it a colour JPEG
(quality 92, blur 0.7 px, lighting falling 20 % across, Gaussian noise).  The
pipeline then runs from detection to the dynamic joint solve.

(a) Error against noise (std as a fraction of full scale) at 25 px radius, and
    against the mean disk radius in pixels at noise 0.02.  Per image: disks
    missed and spurious, centre error (px), loaded contacts (DEM normal force above
    10 % of the largest) not found, and the median and 90th percentile of the
    relative error of the loaded contacts' normal forces.
(b) Time of ``solve_photograph`` (detection included, the picture made
    beforehand) on about 30 disks of mean radius 60 px, ``threads=2``, repeated;
    median, min and max.
(c) ``--photographs``: the photographs granwave did not draw
    (``tests/data/photographs``, 30 disks of 44 and 66 px in family_a), timed
    from reading the PNG to the joint solve (detection, walls, contacts, single
    fits, joint solve), repeated; with the median normal-force error against
    their truth.json.

    python benchmarks/photograph_pipeline.py --photographs --repeat 3

``NUMBA_NUM_THREADS`` is set to 2 (the pipeline's default ``threads=2``).
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import numpy as np  # noqa: E402

from granwave.materials import HOMALITE_100 as H  # noqa: E402
from granwave.photoelastic import camera, detect, network  # noqa: E402

FRAME_TIME = 100e-6
CAMERA = dict(blur_px=0.7, illumination=0.2, jpeg_quality=92)


def dem_frame(n: int, width_in: float, seed: int):
    """DEM result of a polydisperse packing under a pulse on its charge (the test fixture's scene)."""
    from granwave.dem import ContactLaw, Loading, Pulse, Simulation
    from granwave.dem.deposition import random_packing
    a = random_packing(n, width=width_in * 0.0254, polydispersity=0.4, seed=seed)
    sim = Simulation(a, ContactLaw(normal_damping=32.0), Loading(pulses=[Pulse(list(a.tags["charge"]), 1000.0)]),
                     dt=2e-6)
    sim.record_contacts()
    sim.run(duration=FRAME_TIME + 10e-6)
    return a, sim.result()


class Scene:
    """One DEM frame: the disks' forces at FRAME_TIME, the DEM's contact normal forces, and renders at any scale."""

    def __init__(self, n: int = 20, width_in: float = 5.0, seed: int = 2, t: float = FRAME_TIME):
        self.a, res = dem_frame(n, width_in, seed)
        self.t = t
        self.centres, self.ptr, self.fpos, self.fvec = camera.disk_forces_at(res, t)
        k = int(np.argmin(np.abs(res.contact_time - t)))
        self.forces = {frozenset((int(p), int(q))): float(res.contact_normal[k, c])
                       for c, (p, q) in enumerate(res.contact_pairs)}
        self.pulse_now = float(sum(abs(p.amplitude(res.contact_time[k])) for p in res.loading.pulses))

    def ppm_for(self, radius_px: float) -> float:
        return radius_px / float(self.a.radii.mean())

    def render(self, ppm: float):
        a = self.a
        fr = camera.render_forces(self.centres, a.radii, self.ptr, self.fpos, self.fvec, float(a.thickness[0]),
                                  H.fringe_value, H.youngs_modulus, H.poisson_ratio, ppm,
                                  margin=0.3 * float(a.radii.mean()))
        x0, _, _, y1 = fr.extent
        true_px = np.stack([(self.centres[:, 0] - x0) * ppm - 0.5, (y1 - self.centres[:, 1]) * ppm - 0.5], 1)
        return fr, true_px

    def optics(self, ppm: float) -> network.Optics:
        return network.Optics(ppm, float(self.a.thickness[0]), H.fringe_value, H.youngs_modulus, H.poisson_ratio,
                              H.density)

    def radius_range(self, ppm: float):
        r = self.a.radii * ppm
        return 0.85 * r.min(), 1.15 * r.max()

    def loaded(self, frac: float = 0.1) -> dict:
        top = max(self.forces.values())
        return {p: f for p, f in self.forces.items() if f > frac * top}


def match_disks(centres_px, true_px, tol_px):
    """Detected disk -> DEM disk index (-1 when none within ``tol_px``), and the distances."""
    d = np.hypot(*(np.asarray(centres_px)[:, None, :] - true_px[None]).transpose(2, 0, 1))
    idx = d.argmin(axis=1)
    dist = d.min(axis=1)
    idx = np.where(dist < tol_px, idx, -1)
    return idx, dist


def score(scene: Scene, centres_px, true_px, radius_px, contact_forces: dict[frozenset, float]) -> dict:
    """Detection and force errors of one solve; ``contact_forces`` maps DEM id pairs to the fitted normal force."""
    idx, dist = match_disks(centres_px, true_px, 0.5 * radius_px)
    found = set(int(i) for i in idx if i >= 0)
    ok = idx >= 0
    loaded = scene.loaded()
    rel = np.array([abs(contact_forces[p] - f) / f for p, f in loaded.items() if p in contact_forces])
    top = max(scene.forces.values())
    spurious_loads = [abs(v) for p, v in contact_forces.items() if scene.forces.get(p, 0.0) <= 0.0]
    return {
        "disks": int(scene.a.n), "detected": int(len(idx)), "missed": int(scene.a.n - len(found)),
        "spurious": int((~ok).sum() + (ok.sum() - len(found))),
        "centre_err_median_px": float(np.median(dist[ok])) if ok.any() else None,
        "centre_err_max_px": float(dist[ok].max()) if ok.any() else None,
        "loaded_contacts": len(loaded), "loaded_not_found": int(sum(p not in contact_forces for p in loaded)),
        "force_err_median": float(np.median(rel)) if rel.size else None,
        "force_err_p90": float(np.percentile(rel, 90)) if rel.size else None,
        "force_err_max": float(rel.max()) if rel.size else None,
        "open_contact_max_force_frac": float(max(spurious_loads) / top) if spurious_loads else 0.0,
    }


def granwave_forces(scene: Scene, net, true_px) -> dict:
    idx, _ = match_disks(net.disks.centres, true_px, 0.5 * float(np.median(net.disks.radii)))
    ids = scene.a.ids
    c = net.contacts
    out = {}
    for k in range(c.n):
        i, j = int(c.a[k]), int(c.b[k])
        if j < 0 or idx[i] < 0 or idx[j] < 0 or not np.isfinite(net.normal[k]):
            continue
        out[frozenset((int(ids[idx[i]]), int(ids[idx[j]])))] = float(net.normal[k])
    return out


def run_granwave(scene: Scene, radius_px: float, noise: float, seed: int = 1, threads: int = 2) -> dict:
    ppm = scene.ppm_for(radius_px)
    fr, true_px = scene.render(ppm)
    photo = camera.photograph(fr, noise=noise, seed=seed, **CAMERA)
    particles, fringe = detect.channel(photo, "red"), detect.channel(photo, "green")
    t0 = time.perf_counter()
    try:
        net = network.solve_photograph(particles, fringe, scene.radius_range(ppm), scene.optics(ppm), dynamic=True,
                                       threads=threads)
    except ValueError as exc:
        return {"radius_px": radius_px, "noise": noise, "failed": str(exc)}
    sec = time.perf_counter() - t0
    out = {"radius_px": radius_px, "noise": noise, "image": list(photo.shape[:2]), "seconds": sec,
           "contacts_found": int(net.contacts.n)}
    out |= score(scene, net.disks.centres, true_px, radius_px, granwave_forces(scene, net, true_px))
    return out


def timing(n_repeat: int = 3, radius_px: float = 60.0, noise: float = 0.02) -> dict:
    """solve_photograph on ~30 disks of 60 px: the picture made once, the pipeline timed n_repeat times."""
    scene = Scene(n=30, width_in=6.0, seed=3)
    ppm = scene.ppm_for(radius_px)
    fr, true_px = scene.render(ppm)
    photo = camera.photograph(fr, noise=noise, seed=1, **CAMERA)
    particles, fringe = detect.channel(photo, "red"), detect.channel(photo, "green")
    network.solve_photograph(particles, fringe, scene.radius_range(ppm), scene.optics(ppm), dynamic=True)  # warm-up
    secs, parts, cpu = [], [], []
    load_before = os.getloadavg()[0]
    for _ in range(n_repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        disks = detect.detect_disks(particles, scene.radius_range(ppm))
        t1 = time.perf_counter()
        net = network.solve_photograph(particles, fringe, None, scene.optics(ppm), disks=disks, dynamic=True)
        t2 = time.perf_counter()
        secs.append(t2 - t0)
        cpu.append(time.process_time() - c0)
        parts.append((t1 - t0, t2 - t1))
    s = np.array(secs)
    out = {"disks": int(scene.a.n), "detected": int(net.disks.n), "contacts": int(net.contacts.n),
           "mean_radius_px": float(np.mean(net.disks.radii)), "image": list(photo.shape[:2]),
           "runs_s": secs, "median_s": float(np.median(s)), "min_s": float(s.min()), "max_s": float(s.max()),
           "detect_s": [p[0] for p in parts], "contacts_and_solve_s": [p[1] for p in parts],
           "cpu_s": cpu, "load_before": load_before}
    out |= score(scene, net.disks.centres, true_px, radius_px, granwave_forces(scene, net, true_px))
    out["load_after"] = os.getloadavg()[0]
    return out


def photographs(n_repeat: int = 3) -> dict:
    """solve_photograph on tests/data/photographs/family_a, from the PNG to the joint solve, ``n_repeat`` times."""
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "tests" / "data" / "photographs" / "family_a"
    truth = json.loads((folder / "truth.json").read_text())
    optics = network.Optics(1 / truth["pixel_size_m"], truth["thickness_m"], truth["fringe_value_N_per_m"],
                            truth["youngs_Pa"], truth["poisson"], truth["density_kg_per_m3"], truth["field"], 0.9)
    runs, cpu = [], []
    for _ in range(n_repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        img = detect.read_image(folder / "photo.png", "raw")
        net = network.solve_photograph(detect.channel(img, "red"), detect.channel(img, "green"), (40, 70), optics)
        runs.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    centres = np.array([d["centre_px"] for d in truth["disks"]])
    ids = np.hypot(*(net.disks.centres[:, None] - centres[None]).transpose(2, 0, 1)).argmin(axis=1)
    pairs = {frozenset((c["a"], c["b"])): c["normal_N"] for c in truth["contacts"]}
    top = max(pairs.values())
    err = []
    for k in range(net.contacts.n):
        other = int(ids[net.contacts.b[k]]) if net.contacts.b[k] >= 0 else \
            net.contacts.walls[-1 - net.contacts.b[k]]["kind"]
        want = pairs.get(frozenset((int(ids[net.contacts.a[k]]), other)))
        if want is not None and want > 0.1 * top:
            err.append(abs(net.normal[k] - want) / want)
    s = np.array(runs)
    return {"disks": int(net.disks.n), "contacts": int(net.contacts.n), "runs_s": runs, "cpu_s": cpu,
            "median_s": float(np.median(s)), "min_s": float(s.min()), "max_s": float(s.max()),
            "force_err_median": float(np.median(err)), "numba_threads": os.environ.get("NUMBA_NUM_THREADS")}


def table(rows, key):
    print(f"\n{key:>9} | missed | centre px (med / max) | loaded (not found) | err median | err p90 | err max | s")
    for r in rows:
        if "failed" in r:
            print(f"{r[key]:>9} | failed: {r['failed']}")
            continue
        print(f"{r[key]:>9} | {r['missed']:>6} | {r['centre_err_median_px']:.2f} / {r['centre_err_max_px']:.2f}"
              f" | {r['loaded_contacts']} ({r['loaded_not_found']}) | {100 * r['force_err_median']:.1f} %"
              f" | {100 * r['force_err_p90']:.1f} % | {100 * r['force_err_max']:.1f} % | {r['seconds']:.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json")
    ap.add_argument("--noise", default="0,0.01,0.02,0.05,0.1")
    ap.add_argument("--radii", default="15,25,40,60")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--skip", default="", help="comma list of parts to skip: noise,radius,timing")
    ap.add_argument("--photographs", action="store_true", help="only time the photographs of tests/data")
    args = ap.parse_args()
    if args.photographs:
        out = photographs(args.repeat)
        print(json.dumps(out, indent=1))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(out, fh, indent=1)
        return
    noises = [float(x) for x in args.noise.split(",")]
    radii = [float(x) for x in args.radii.split(",")]
    if args.quick:
        noises, radii, args.repeat = [0.02], [25.0], 1
    skip = set(filter(None, args.skip.split(",")))
    out = {"camera": CAMERA, "frame_time_s": FRAME_TIME, "cpus": os.cpu_count(), "load_start": os.getloadavg()}
    scene = Scene()
    out["scene"] = {"disks": scene.a.n, "contacts_loaded": len(scene.loaded()), "pulse_at_frame_N": scene.pulse_now}
    if "noise" not in skip:
        out["vs_noise"] = [run_granwave(scene, 25.0, nz) for nz in noises]
        table(out["vs_noise"], "noise")
    if "radius" not in skip:
        out["vs_radius"] = [run_granwave(scene, r, 0.02) for r in radii]
        table(out["vs_radius"], "radius_px")
    if "timing" not in skip:
        out["timing_30_disks_60px"] = tm = timing(args.repeat)
        print(f"\n30 disks at 60 px, 2 threads: median {tm['median_s']:.1f} s (min {tm['min_s']:.1f}, max "
              f"{tm['max_s']:.1f}) over {len(tm['runs_s'])} runs; load {tm['load_before']:.2f} -> "
              f"{tm['load_after']:.2f}")
    out["load_end"] = os.getloadavg()
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
