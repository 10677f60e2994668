"""Chains of white Vermont marble disks in the DEM (Paper I): materials, gauge records, calibration, repeated loading.

Disks 31.75 mm in diameter and 12.7 mm thick (Paper I, "Experimental procedure").

Elastic properties: calcite's (:mod:`granwave.rock.calcite`, engine-free, so the
Brazilian tests read their weights without the DEM).  The four grades differ in
microstructure, not mineral, so they share these constants and differ in contact
stiffness, which is calibrated.

Contact stiffness.  K_n = alpha pi h E1 E2 / (2 (E1 + E2)) (Paper C eq. 2.10,
:func:`granwave.dem.dynamic_stiffness`); alpha is calibrated per grade to the
report's speeds and attenuation (the targets live in :mod:`granwave.report.rock`) with
:func:`granwave.analysis.calibration.calibrate`.  Those speeds are calibration
targets, not predictions.

Speeds are measured as the report measured them: strain gauges 7 mm above the
contacts of the first, second, fourth and seventh disks, the peaks of the strain
profiles, a least-squares line (:mod:`granwave.rock.gauges`); the gauge strains
come from the DEM's contact forces through the Hertz gauge model
(:mod:`granwave.rock.hertz_gauge`), the contact quasi-static as Paper I assumes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from granwave import assembly as asm
from granwave.analysis import calibration, waves
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, dynamic_stiffness
from granwave.materials import Material
from granwave.rock import gauges, hertz_gauge
from granwave.rock.calcite import CALCITE

DIAMETER = 31.75e-3
THICKNESS = 12.7e-3
RADIUS = DIAMETER / 2
GAUGE_HEIGHT = 7e-3                 # "strain gages mounted 7mm from the contact point"
GAUGE_DISKS = (1, 2, 4, 7)          # "the first, second, fourth and the seventh disks"
PULSE_DURATION = 75e-6              # "a typical duration of the pulse at the contact was 75 microseconds"
ATTENUATION_OVER = 9                # the drop is read over "the next nine disks" (its 25 % is the report's figure)
PEAK = 5000.0                       # input scale, N; the chain is linear so speeds and drops do not depend on it
DT = 2e-6                           # the records' sampling: 37 samples over the pulse, under the critical step
EXAMPLE_RECORD = "marble_A_gauge_record.csv"   # in granwave/data/rock, made by examples/make_marble_gauge_record.py
N_DISKS = 13                        # the gauges of the nine-disk drop, and one disk more before the free end



def chain(n: int = N_DISKS):
    return asm.chain(n, diameter=DIAMETER, thickness=THICKNESS, material=CALCITE)


def long_wave_stiffness(speed: float) -> float:
    """K_n whose undamped chain has long-wave speed ``speed``: c = D sqrt(K_n / m) (a starting point only)."""
    m = CALCITE.density * np.pi * RADIUS ** 2 * THICKNESS
    return m * (speed / DIAMETER) ** 2


def alpha_of(kn: float) -> float:
    """The alpha of Paper C eq. 2.10 that gives a marble pair this K_n."""
    return kn / dynamic_stiffness(CALCITE.youngs_modulus, CALCITE.youngs_modulus, THICKNESS, alpha=1.0)


def simulate(kn: float, cn: float, n: int = N_DISKS, peak: float = PEAK, duration: float | None = None):
    """The explosive pulse (triangular, 75 us) on the top disk of a free chain; normal springs and dashpots only."""
    a = chain(n)
    law = ContactLaw(normal_stiffness=kn, tangential_stiffness_ratio=0.0, friction=None, normal_damping=cn)
    sim = Simulation(a, law, Loading(pulses=[Pulse([0], peak, PULSE_DURATION)]), dt=DT)
    sim.record_contacts(stride=1)
    # long enough for the peak to pass contact 10 at 900 m/s, slower than any chain here
    sim.run(duration=duration or (ATTENUATION_OVER + 2) * DIAMETER / 900.0 + 2 * PULSE_DURATION)
    return sim.result()


def gauge_record(res, contacts=None, height: float = GAUGE_HEIGHT, noise: float = 0.0, seed: int = 0,
                 material: Material = CALCITE) -> gauges.GaugeRecord:
    """Gauge strains 7 mm above the given contacts (index k: between disks k and k+1, 0 at the top), from the DEM's
    contact forces through the Hertz gauge model; white noise of standard deviation ``noise`` (strain) added.

    Positions are the contacts' distances down the chain from the first contact.
    """
    contacts = [d - 1 for d in GAUGE_DISKS] if contacts is None else list(contacts)
    f = np.stack([res.history(k, k + 1) for k in contacts], axis=1)
    b = np.sqrt(2 * np.clip(f, 0, None) * hertz_gauge.chain_delta(material, RADIUS) / (np.pi * THICKNESS))
    eps = np.where(b > 0, hertz_gauge.strain(height, np.where(b > 0, b, 1.0), material, RADIUS), 0.0)
    eps = eps + np.random.default_rng(seed).normal(0.0, noise, eps.shape) if noise > 0 else eps
    return gauges.GaugeRecord(res.contact_time, eps, DIAMETER * np.asarray(contacts, float),
                              [f"disk{k + 1}" for k in contacts], height)


def chain_measure(kn: float, cn: float) -> tuple[float, float]:
    """(speed from the four gauges' peaks, drop of the peak gauge strain over nine disks after the first contact)."""
    res = simulate(kn, cn)
    speed = gauges.analyse(gauge_record(res)).speed
    peaks = np.abs(gauge_record(res, [1, 1 + ATTENUATION_OVER]).strain).max(axis=0)
    return speed, float(1 - peaks[1] / peaks[0])


def calibrate_chain(target_speed: float, target_drop: float, start_damping: float = 150.0):
    """Fit (K_n, C_n) of the marble chain to a speed and the nine-disk drop (granwave.analysis.calibration).

    ``calibrate`` bounds K_n and C_n for Homalite disks (0.5-50 MN/m, 0-500 N s/m);
    the marble chain is stiffer and needs near-critical dashpots for its drop, so
    both are handed over in units of ``scale`` = the target's long-wave stiffness
    over 5 MN/m, which puts the start in the middle of the bounds.
    Returns (K_n, C_n, Calibration).
    """
    scale = long_wave_stiffness(target_speed) / 5e6
    cal = calibration.calibrate(lambda k, c: chain_measure(k * scale, c * scale), target_speed, target_drop,
                                start=(5e6, start_damping), diff_step=1e-2)
    return cal.normal_stiffness * scale, cal.normal_damping * scale, cal


def stiffness_for_speed(speed: float, cn: float, guess: float) -> float:
    """K_n at which the chain's gauge speed is ``speed`` (damping held), brentq on ln K_n."""
    f = lambda lk: chain_measure(np.exp(lk), cn)[0] - speed  # noqa: E731
    return float(np.exp(brentq(f, np.log(guess) - 1.0, np.log(guess) + 1.0, xtol=1e-3)))


@dataclass
class CompactionLaw:
    """K_n after k shocks: K0 (1 + a (1 - exp(-k / k_c))) -- compaction closing voids and microcracks stiffens the
    contacts towards a limit (the closure-stiffening of rock joints, Goodman 1976; Bandis, Lumsden & Barton 1983).
    The later fall (micro-cracking, a (1 - D) factor in damage mechanics, Kachanov 1958) is not in it: the text
    gives no speed for it (docs/rock.md)."""

    k0: float
    a: float
    kc: float
    damping: float

    def stiffness(self, k) -> np.ndarray:
        return self.k0 * (1 + self.a * (1 - np.exp(-np.asarray(k, float) / self.kc)))


def calibrate_compaction(undamaged: float, first: float, terminal: float, drop: float) -> tuple[CompactionLaw, dict]:
    """The repeated-loading experiment's law fitted to the speeds undamaged -> after one shock -> terminal (Paper I,
    Fig. 8: 1080 -> 1400 -> 1450 m/s).

    K0 and C_n from :func:`calibrate_chain` at the undamaged speed and the nine-disk ``drop``; K1 and K_inf,
    the stiffnesses of the DEM chain at the speeds after one shock and the terminal
    speed (C_n held); then a = K_inf / K0 - 1 and exp(-1/k_c) = 1 - (K1/K0 - 1) / a.
    """
    k0, cn, cal = calibrate_chain(undamaged, drop)
    k1 = stiffness_for_speed(first, cn, k0 * (first / undamaged) ** 2)
    kinf = stiffness_for_speed(terminal, cn, k0 * (terminal / undamaged) ** 2)
    a = kinf / k0 - 1
    kc = -1.0 / np.log(1 - (k1 / k0 - 1) / a)
    return CompactionLaw(k0, a, kc, cn), {"calibration": cal, "k1": k1, "k_inf": kinf}


def repeated_loading(law: CompactionLaw, loadings: int = 6) -> np.ndarray:
    """The scenario: the chain shocked ``loadings`` times, K_n after each shock from the law, the speed measured by
    the four gauges each time (as Paper I did); index 0 is the undamaged chain."""
    return np.array([chain_measure(float(law.stiffness(k)), law.damping)[0] for k in range(loadings + 1)])


def example_record(kn: float, cn: float, noise: float = 0.02, seed: int = 0) -> tuple[gauges.GaugeRecord, float]:
    """The shipped example: the chain's four gauges with white noise of ``noise`` x the largest peak strain, and the
    speed that went in -- the least-squares speed of the noise-free contact-force peaks at the same contacts."""
    res = simulate(kn, cn)
    clean = gauge_record(res)
    rec = gauge_record(res, noise=noise * float(np.abs(clean.strain).max()), seed=seed)
    contacts = [d - 1 for d in GAUGE_DISKS]
    arrivals = [waves.arrival_time(res.contact_time, res.history(k, k + 1)) for k in contacts]
    rec.meta = {"normal_stiffness": f"{kn:.9g} N/m", "normal_damping": f"{cn:.9g} N*s/m",
                "noise": f"{noise:g}", "seed": str(seed)}
    return rec, waves.wave_speed(clean.positions, arrivals).speed
