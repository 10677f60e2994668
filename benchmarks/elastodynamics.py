"""Benchmark: the finite element package of elastic bodies in contact (granwave.elastodynamics).

    python benchmarks/elastodynamics.py paper-h [--experiment 4] [--fine-mm 0.1] [--size-mm 1.5] [--t-end-us 250]
    python benchmarks/elastodynamics.py two-disk-fit
    python benchmarks/elastodynamics.py chain [--disks 7]
    python benchmarks/elastodynamics.py scaling

paper-h: one of Paper H's experiments (report.contact) at ``--fine-mm`` elements at the contact, charge scaled to
N_max = 30 (goal: 250 us in under 5 min on 2 cores).  two-disk-fit: the continuum set's fit, two 25.4 mm disks at
2 mm / 0.25 mm elements, 250 us (goal: under 2 min).  chain: the report's chain figures from the continuum (speed by
peak arrival, peak drop over 5 diameters).  scaling: two disks at finer and finer meshes, time per step.
Run with NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def paper_h(args):
    from granwave.elastodynamics import scenario
    from granwave.report import contact as C

    t0 = time.perf_counter()
    scale = C.charge_scale(C.EXPERIMENTS[args.experiment][1], args.size_mm * 1e-3, args.fine_mm * 1e-3)
    t1 = time.perf_counter()
    sp = C.spec(args.experiment, scale, args.size_mm * 1e-3, args.fine_mm * 1e-3, t_end=args.t_end_us * 1e-6)
    sp["run"]["min_elements_per_wavelength"] = 4
    sc = scenario.build(sp)
    t2 = time.perf_counter()
    run = scenario.run(sc)
    t3 = time.perf_counter()
    ln = 1e3 * C.lengths(run)
    print(f"Paper H experiment {args.experiment}: {sc.model.t.shape[1]} triangles, {sc.model.p.shape[1]} nodes "
          f"(half model), dt = {run.dt * 1e9:.1f} ns, {int(round(sc.t_end / run.dt))} steps")
    print(f"charge scale run {t1 - t0:.1f} s, mesh + assembly + dt_crit {t2 - t1:.1f} s, {args.t_end_us:g} us run "
          f"{t3 - t2:.1f} s, total {t3 - t0:.1f} s")
    print(f"  largest contact length {ln.max():.2f} mm at {run.time[ln.argmax()] * 1e6:.1f} us; closed (us): "
          f"{[(round(a * 1e6, 1), round(b * 1e6, 1)) for a, b in C.closed_intervals(run)]}")
    for t in (56, 84, 155, 210, 215, 232):
        if t <= args.t_end_us:
            print(f"  contact length at {t} us: {ln[np.argmin(np.abs(run.time - t * 1e-6))]:.2f} mm")
    if args.experiment == 1 and args.t_end_us >= C.S2S1_TIME * 1e6:
        f = C.s2s1(run)
        print(f"  S front at 113 us: {f['depth'] * 1e3:.1f} mm from the contact (theory c_s (t - t_P) "
              f"{f['S2P1 theory'] * 1e3:.1f} mm)")
    if C.EXPERIMENTS[args.experiment][1] == "top":
        print(f"  contact impulse (N s) from the P, S, R arrivals: {C.transfer_split(run, args.experiment)}")


def two_disk_fit(args):
    from granwave.report import contact as C

    t0 = time.perf_counter()
    c = C.continuum_fit(2e-3, 0.25e-3)
    t1 = time.perf_counter()
    lin, hz = c["linear"], c["hertz"]
    print(f"two-disk fit (2 mm / 0.25 mm, 250 us): {t1 - t0:.1f} s; K_n = {lin.stiffness:.4g} N/m (alpha "
          f"{c['alpha']:.4f}), C_n = {lin.damping:.3g} N s/m, Hertz K = {hz.stiffness:.4g} N/m^1.5, duration "
          f"{c['duration'] * 1e6:.1f} us")


def chain(args):
    from granwave.elastodynamics import chain as ch

    t0 = time.perf_counter()
    run = ch.run_chain(n=args.disks, t_end=(50 + 27 * args.disks) * 1e-6, size=2e-3, fine=0.25e-3, every=4)
    t1 = time.perf_counter()
    f, t = ch.peak_arrivals(run)
    print(f"{args.disks}-disk chain (2 mm / 0.25 mm): {t1 - t0:.1f} s; peak arrival speed "
          f"{ch.wave_speed(run):.0f} m/s; peaks {np.round(f).astype(int).tolist()} N at "
          f"{np.round(t * 1e6, 1).tolist()} us; drop over 5 diameters (contact 1 to 6) {1 - f[5] / f[0]:.3f}")


def scaling(args):
    from granwave.elastodynamics import boundaries, contact, integrate, loads
    from granwave.elastodynamics import chain as ch
    from granwave.elastodynamics import bodies, model

    for size, fine in ((4e-3, 1e-3), (2e-3, 0.5e-3), (1e-3, 0.25e-3), (0.5e-3, 0.25e-3), (0.25e-3, 0.25e-3)):
        t0 = time.perf_counter()
        m = model.assemble(bodies.chain(2, ch.DIAMETER, ch.HOMALITE_100, ch.THICKNESS, size, fine))
        sup = boundaries.supports(m)
        dt = 0.9 * m.critical_step()
        t1 = time.perf_counter()
        ld = loads.edge_patch(m, "disk0", (0, ch.DIAMETER / 2), 2e-3, 1e3, loads.Pulse("triangular", 60e-6))
        steps = 400
        integrate.march(m, sup, [ld], steps * dt, [contact.Pair("disk0", "disk1", reach=3e-3)], dt=dt, every=4)
        t2 = time.perf_counter()
        print(f"size {size * 1e3:g} mm / fine {fine * 1e3:g} mm: {m.t.shape[1]} triangles, {m.n_dofs} dofs; mesh + "
              f"assembly + dt_crit {t1 - t0:.2f} s; {steps} steps {t2 - t1:.2f} s, "
              f"{1e3 * (t2 - t1) / steps:.2f} ms per step (its dt_crit check included)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("paper-h", "two-disk-fit", "chain", "scaling"))
    ap.add_argument("--experiment", type=int, default=4, choices=(1, 2, 3, 4))
    ap.add_argument("--fine-mm", type=float, default=0.1)
    ap.add_argument("--size-mm", type=float, default=1.5)
    ap.add_argument("--t-end-us", type=float, default=250.0)
    ap.add_argument("--disks", type=int, default=7)
    args = ap.parse_args()
    {"paper-h": paper_h, "two-disk-fit": two_disk_fit, "chain": chain, "scaling": scaling}[args.what](args)


if __name__ == "__main__":
    main()
