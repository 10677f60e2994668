"""Virtual calibration of the transfer coefficients (Paper D): its three calibration series run in the DEM.

Paper D measured C_j = P_out / P_in (eq. 2) photoelastically on isolated two-,
three- and four-contact-point models (Fig. 3), the angles varied one series at a
time.  Here the same models are built at any angles and run with the engine, so
a table needs no laboratory.  The sweep runs on dask.distributed and keeps every
finished point in its folder, so a sweep that is run again only computes what
is missing.
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from granwave.analysis import waves
from granwave.dem import ContactLaw, Loading, Pulse, Simulation
from granwave.transfer import geometry
from granwave.transfer.tables import CoefficientTable, write_csv

D = 25.4e-3


@dataclass(frozen=True)
class VirtualTest:
    """How each model is loaded and run: the contact law, the charge's pulse, the time step."""

    law: ContactLaw
    peak: float = 1000.0
    pulse_duration: float = 60e-6
    pulse_shape: str = "triangular"
    dt: float = 2e-6
    n_in: int = 4
    n_out: int = 4

    def parameters(self) -> dict:
        law = asdict(self.law)
        law.pop("pairs")
        return {**{f"contact.{k}": v for k, v in law.items()}, "peak": self.peak,
                "pulse_duration": self.pulse_duration, "pulse_shape": self.pulse_shape, "dt": self.dt,
                "n_in": self.n_in, "n_out": self.n_out}


def model(theta1: float, theta2: float, theta3: float, n_in: int = 4, n_out: int = 4):
    """The Paper D model for these angles; 90 degrees means no such output contact.

    The angles do not say on which side contact 2 lies (Paper D's tables ignore
    it); it goes to the right where the disks fit, else to the left.
    """
    if theta1 >= 90 and theta3 >= 90:
        return geometry.two_contact_model(theta2, n_in=n_in, n_out=n_out)
    build = (lambda side: geometry.three_contact_model(theta1, theta2, side2=side, n_in=n_in, n_out=n_out)) \
        if theta3 >= 90 else \
        (lambda side: geometry.four_contact_model(theta1, theta2, theta3, side2=side, n_in=n_in, n_out=n_out))
    try:
        return build(+1)
    except ValueError:
        return build(-1)


def _run(test: VirtualTest, a):
    """One model run: the charge's pulse down the input chain, every contact recorded."""
    loading = Loading(pulses=[Pulse(list(a.tags["charge"]), test.peak, test.pulse_duration,
                                    shape=test.pulse_shape)])
    sim = Simulation(a, test.law, loading, dt=test.dt)
    sim.record_contacts(stride=1)
    sim.run(duration=(test.n_in + test.n_out + 2) * D / 700.0 + 3 * test.pulse_duration)
    return sim.result()


def measure(test: VirtualTest, theta1: float, theta2: float, theta3: float) -> dict[int, float]:
    """C_j = peak at output contact j / peak at the input contact (Paper D, eq. 2) of one DEM run."""
    a = model(theta1, theta2, theta3, test.n_in, test.n_out)
    res = _run(test, a)
    p_in = res.peak(*a.tags["input"])[0]
    return {j: res.peak(*a.tags[f"output{j}"])[0] / p_in for j in (1, 2, 3) if f"output{j}" in a.tags}


@dataclass(frozen=True)
class PulseCurve:
    """How long the contact load lasts behind a branch angle (Paper F, Fig. 12), and the chain's speed.

    Measured on two-contact models: ``duration[k]`` (s) is the time the first
    output contact behind angle ``theta[k]`` (degrees) stays above 5 % of its
    peak; ``speed`` (m/s) the peak's speed down the straight (theta = 0) model.
    These are what ``predict(superpose="time")`` needs.
    """

    theta: np.ndarray
    duration: np.ndarray
    speed: float

    def __call__(self, theta) -> np.ndarray:
        """The duration behind each branch angle, interpolated linearly (held beyond the last measured angle)."""
        return np.interp(np.asarray(theta, float), self.theta, self.duration)


def pulse_curve(test: VirtualTest, thetas=(0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0)) -> PulseCurve:
    """Run a two-contact model at each branch angle and measure the output pulse's duration (Paper F, Fig. 12)."""
    durations, speed = [], None
    for theta in thetas:
        a = geometry.two_contact_model(theta, n_in=test.n_in, n_out=test.n_out)
        res = _run(test, a)
        durations.append(waves.pulse_duration(res.contact_time, res.history(*a.tags["output2"])))
        if theta == 0:
            chain = list(a.tags["input_disks"]) + list(a.tags["output2_disks"])[1:]
            speed = waves.path_speed(res, chain)
    if speed is None:
        raise ValueError("pulse_curve: thetas must include 0 (the straight chain gives the speed)")
    return PulseCurve(np.asarray(thetas, float), np.asarray(durations), float(speed))


def series(which: str, step: float = 5.0) -> list[tuple[float, float, float]]:
    """The angles of one of Paper D's calibration series, every ``step`` degrees.

    ``two``: theta1 = theta3 = 90, theta2 from 0 (Fig. 4, curve 1); ``three``:
    theta3 = 90, theta1 = 30, 45, 60, 75 (Fig. 4's other curves), theta2 swept;
    ``four``: theta2 = 0, theta1 and theta3 swept from 60 (Figs. 5, 6: two equal
    disks on one centre need 60 degrees between them).
    """
    sweep = np.arange(0.0, 90.0, step)
    if which == "two":
        return [(90.0, float(t), 90.0) for t in sweep]
    if which == "three":
        return [(float(t1), float(t2), 90.0) for t1 in (30.0, 45.0, 60.0, 75.0) for t2 in sweep if t1 + t2 >= 60]
    if which == "four":
        wide = sweep[sweep >= 60]
        return [(float(t1), 0.0, float(t3)) for t1 in wide for t3 in wide]
    raise ValueError(f"series {which!r}: use 'two', 'three' or 'four' (the models of Paper D, Fig. 3)")


FIELDS = ("j", "theta1_deg", "theta2_deg", "theta3_deg", "C")


def _done(path: Path) -> dict[tuple[float, float, float], list]:
    if not path.exists():
        return {}
    done: dict = {}
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            key = (float(row["theta1_deg"]), float(row["theta2_deg"]), float(row["theta3_deg"]))
            done.setdefault(key, []).append((int(row["j"]), float(row["C"])))
    return done


def sweep(test: VirtualTest, points, folder: str | Path, client=None, source: str = "granwave DEM",
          progress=None) -> CoefficientTable:
    """Run every angle triple (on dask.distributed) and gather them into a table stored in ``folder``.

    ``folder/points.csv`` gets each finished point as it arrives, so an
    interrupted sweep loses nothing and skips it when run again; ``client`` is a
    dask Client (an existing scheduler's) or None for a local cluster of two
    workers.  ``folder/table.csv`` is the table, with the test's parameters.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    store = folder / "points.csv"
    done = _done(store)
    todo = [tuple(map(float, p)) for p in points if tuple(map(float, p)) not in done]
    if todo:
        from dask.distributed import Client, LocalCluster, as_completed

        own = None
        if client is None:
            own = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(own)
        try:
            new = not store.exists()
            with store.open("a", newline="") as fh:
                w = csv.writer(fh)
                if new:
                    w.writerow(FIELDS)
                futures = {client.submit(measure, test, *p, pure=False): p for p in todo}
                for k, fut in enumerate(as_completed(futures)):
                    p = futures[fut]
                    c = fut.result()
                    for j, value in c.items():
                        w.writerow([j, *p, repr(value)])
                    fh.flush()
                    done[p] = list(c.items())
                    if progress:
                        progress(k + 1, len(todo))
        finally:
            if own is not None:
                client.close()
                own.close()
    rows = [(j, *p, c) for p in map(lambda q: tuple(map(float, q)), points) for j, c in done[p]]
    table = CoefficientTable(rows, source=source, parameters=test.parameters())
    write_csv(table, folder / "table.csv")
    return table
