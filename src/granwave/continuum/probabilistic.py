"""Probabilistic distributed body study (Paper A, ref. 34): l and v_a as random variables.

Monte Carlo over the periodic distribution (eq. 14): each sample draws v_a and l from
normal distributions truncated to their physical ranges (0 < v_a <= 1, l > 0), and
the study returns the expected value and +-1 standard deviation of the average wave
speed and of the amplitude vs depth.  Vectorised over samples; chunks go to a
dask.distributed cluster (a local one by default) when the sample is large.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import truncnorm

from granwave.continuum.dbt import Constitutive, amplitude_rk4, fast_speed, periodic

LARGE_SAMPLE = 50_000


@dataclass
class MonteCarloResult:
    depth: np.ndarray
    speed_mean: np.ndarray
    speed_std: np.ndarray
    amplitude_mean: np.ndarray
    amplitude_std: np.ndarray
    n_samples: int
    seed: int


RK4_STEPS_PER_PERIOD = 64


def sample(mean_va, std_va, mean_l, std_l, n, seed):
    """Truncated-normal samples of v_a in (0, 1] and l in (0, inf)."""
    rng = np.random.default_rng(seed)

    def tn(mean, std, lo, hi):
        if std == 0:
            return np.full(n, float(mean))
        return truncnorm.rvs((lo - mean) / std, (hi - mean) / std, loc=mean, scale=std, size=n, random_state=rng)
    return tn(mean_va, std_va, 1e-9, 1.0), tn(mean_l, std_l, 1e-12, np.inf)


def _chunk(c: Constitutive, va, l, a0, x_end, n_depth):
    d = periodic(va[:, None], l[:, None])
    x = np.linspace(0.0, x_end, n_depth + 1)
    # local speed on a grid 8 times finer, travel time by the trapezoid rule
    fine = np.linspace(0.0, x_end, 8 * n_depth + 1)
    slow = 1.0 / fast_speed(c, d, fine[None, :])
    t = np.concatenate([np.zeros((va.size, 1)), np.cumsum(0.5 * (slow[:, 1:] + slow[:, :-1]) * np.diff(fine), 1)], 1)
    avg = x[None, 1:] / t[:, ::8][:, 1:]
    # RK4 on eq. 10, vectorised over the samples (one distribution per sample), on steps of at most the
    # shortest period / 64 whatever the output depths; a at the n_depth + 1 depths
    sub = max(1, int(np.ceil(x_end / n_depth / (d.scale / RK4_STEPS_PER_PERIOD))))
    _, a = amplitude_rk4(c, d, a0, x_end, n_depth * sub)
    a = a[::sub].T
    return avg.sum(0), (avg ** 2).sum(0), a.sum(0), (a ** 2).sum(0)


def monte_carlo(c: Constitutive, mean_va: float, std_va: float, mean_l: float, std_l: float, a0: float,
                x_end: float, n_depth: int = 1000, n_samples: int = 10_000, seed: int = 0, chunk: int = 2000,
                client=None) -> MonteCarloResult:
    """Expected value and standard deviation of the average speed and amplitude vs depth.

    ``client``: a dask.distributed Client; None starts a local cluster only when
    ``n_samples`` >= 50,000, and computes in this process otherwise.
    """
    if n_samples < 2:
        raise ValueError("monte_carlo: n_samples >= 2")
    va, l = sample(mean_va, std_va, mean_l, std_l, n_samples, seed)
    # eq. 13 at the steepest point of each sample's periodic distribution
    worst = c.lambda_e + 0.5 * c.alpha_e * ((1 - va) * 2 * np.pi / l) ** 2
    bad = np.nonzero(worst < 0)[0]
    if bad.size:
        k = bad[0]
        raise ValueError(f"monte_carlo: {bad.size} of {n_samples} samples (e.g. v_a = {va[k]:.4g}, l = {l[k]:.4g} m) "
                         "break eq. 13 (imaginary wave speed); narrow std_va or std_l, or raise mean_l")
    bounds = [(i, min(i + chunk, n_samples)) for i in range(0, n_samples, chunk)]
    own_cluster = None
    if client is None and n_samples >= LARGE_SAMPLE:
        from dask.distributed import Client, LocalCluster
        own_cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(own_cluster)
    try:
        if client is None:
            parts = [_chunk(c, va[a:b], l[a:b], a0, x_end, n_depth) for a, b in bounds]
        else:
            futures = [client.submit(_chunk, c, va[a:b], l[a:b], a0, x_end, n_depth) for a, b in bounds]
            parts = client.gather(futures)
    finally:
        if own_cluster is not None:
            client.close()
            own_cluster.close()
    s1, s2, a1, a2 = (sum(p[k] for p in parts) for k in range(4))
    n = n_samples
    x = np.linspace(0.0, x_end, n_depth + 1)
    speed_mean = s1 / n
    amp_mean = a1 / n
    return MonteCarloResult(
        depth=x[1:], speed_mean=speed_mean, speed_std=np.sqrt(np.maximum(s2 / n - speed_mean ** 2, 0) * n / (n - 1)),
        amplitude_mean=amp_mean[1:], amplitude_std=np.sqrt(np.maximum(a2 / n - amp_mean ** 2, 0) * n / (n - 1))[1:],
        n_samples=n, seed=seed)
