"""What a run recorded: contact and disk histories, peaks, the energy budget (SI, user disk ids).

Engine-free: analysis, the camera, the report and readers of ``results.nc`` use it without loading numba.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from granwave.assembly.core import Assembly
    from granwave.dem.loads import Loading


@dataclass
class SimulationResult:
    """Everything a run recorded, in the user's disk ids (SI units)."""

    contact_pairs: np.ndarray
    contact_time: np.ndarray
    contact_normal: np.ndarray
    contact_tangential: np.ndarray
    peak_pairs: np.ndarray
    peak_normal: np.ndarray
    peak_time: np.ndarray
    wall_peak_pairs: np.ndarray             # (W, 2): disk id, wall index (order of Loading.walls)
    wall_peak_normal: np.ndarray
    wall_peak_time: np.ndarray
    disk_ids: np.ndarray
    disk_time: np.ndarray
    disk_position: np.ndarray
    disk_velocity: np.ndarray
    disk_omega: np.ndarray
    disk_rotation: np.ndarray
    energy_time: np.ndarray
    energy: dict[str, np.ndarray]
    assembly: Assembly
    parameters: dict
    loading: Loading | None = None
    # disk-wall histories at contact_time (Simulation.record_contacts(walls=True)) of every disk-wall contact
    # that carried force, by (disk id, wall) ascending; the force on the disk is -(F_n n + F_t t), at the rim
    # point centre + R n, n the unit vector from its centre to the wall ((0, 0) while open), t = (n_y, -n_x)
    wall_contact_pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))  # disk id, wall
    wall_contact_normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))           # (T, W) N
    wall_contact_tangential: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))       # (T, W) N
    wall_contact_direction: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))     # (T, W, 2)

    def history(self, disk_a: int, disk_b: int) -> np.ndarray:
        """Normal force history of the contact between two disks (ids)."""
        for k, (a, b) in enumerate(self.contact_pairs):
            if {int(a), int(b)} == {disk_a, disk_b}:
                return self.contact_normal[:, k]
        raise KeyError(f"contact {disk_a}-{disk_b} was not recorded; pass it to record_contacts(pairs=...)")

    def peak(self, disk_a: int, disk_b: int) -> tuple[float, float]:
        """(peak normal force N, time of peak s) of a contact; (0, nan) if it never closed."""
        for k, (a, b) in enumerate(self.peak_pairs):
            if {int(a), int(b)} == {disk_a, disk_b}:
                return float(self.peak_normal[k]), float(self.peak_time[k])
        return 0.0, float("nan")


def parabolic_peak_time(t: np.ndarray, f: np.ndarray) -> float:
    """Time of the maximum of sampled f, refined by a parabola through the three samples around it.

    On equal steps the vertex lies within half a step of the largest sample; at the ends
    of the record, or on a flat top, the sample's own time.
    """
    t = np.asarray(t, float)
    f = np.asarray(f, float)
    k = int(np.argmax(f))
    if 0 < k < f.size - 1:
        den = f[k - 1] - 2 * f[k] + f[k + 1]
        if den < 0:
            return float(t[k] + 0.5 * (f[k - 1] - f[k + 1]) / den * (t[k + 1] - t[k]))
    return float(t[k])
