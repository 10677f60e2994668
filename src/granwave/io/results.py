"""Writing a run's results: netCDF (xarray), summary.json, VTK for ParaView, a force plot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import granwave
from granwave.results import SimulationResult
from granwave.files import atomic_write


def load(path: str | Path) -> SimulationResult:
    """A result back from its results.nc (for rendering, analysis, figures)."""
    return SimulationResult.open(path)


def summary(res: SimulationResult) -> dict:
    """Per-contact peaks (disk pairs, then disk-wall contacts) and the run's parameters, for summary.json."""
    contacts = [
        {"disk_a": int(a), "disk_b": int(b), "peak_normal_force_N": float(f), "time_of_peak_s": float(t)}
        for (a, b), f, t in zip(res.peak_pairs, res.peak_normal, res.peak_time)
    ]
    walls = [
        {"disk": int(d), "wall": int(w), "peak_normal_force_N": float(f), "time_of_peak_s": float(t)}
        for (d, w), f, t in zip(res.wall_peak_pairs, res.wall_peak_normal, res.wall_peak_time)
    ]
    return {"granwave_version": granwave.__version__, "parameters": res.parameters, "contacts": contacts,
            "wall_contacts": walls}


def write_outputs(res: SimulationResult, out: str | Path, extra: dict | None = None, plot_pairs=None) -> dict:
    """Write results.nc, summary.json, vtk/ and contact_forces.png into ``out``; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    paths["results"] = res.to_netcdf(out / "results.nc")
    summ = summary(res)
    if extra:
        summ.update(extra)
    paths["summary"] = out / "summary.json"
    atomic_write(paths["summary"], lambda p: p.write_text(json.dumps(summ, indent=1)))
    paths["vtk"] = write_vtk(res, out / "vtk")
    paths["plot"] = out / "contact_forces.png"
    plot_histories(res, paths["plot"], pairs=plot_pairs)
    return paths


def write_vtk(res: SimulationResult, folder: Path) -> Path:
    """Disks as points (radius, velocity, spin) per recorded frame, and the contact network with peak forces."""
    from pyevtk.hl import linesToVTK, pointsToVTK
    from pyevtk.vtk import VtkGroup

    folder.mkdir(parents=True, exist_ok=True)
    a = res.assembly
    group = VtkGroup(str(folder / "disks"))
    radius_of = dict(zip(a.ids.tolist(), a.radii))
    if res.disk_time.size:
        rad = np.array([radius_of[int(i)] for i in res.disk_ids])
        for f, t in enumerate(res.disk_time):
            p = res.disk_position[f]
            name = str(folder / f"disks_{f:05d}")
            pointsToVTK(name, np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), np.zeros(p.shape[0]),
                        data={"radius": rad, "vx": np.ascontiguousarray(res.disk_velocity[f, :, 0]),
                              "vy": np.ascontiguousarray(res.disk_velocity[f, :, 1]),
                              "spin": np.ascontiguousarray(res.disk_omega[f]), "id": res.disk_ids.astype(float)})
            group.addFile(filepath=name + ".vtu", sim_time=float(t))
    else:
        name = str(folder / "disks_00000")
        pointsToVTK(name, a.positions[:, 0].copy(), a.positions[:, 1].copy(), np.zeros(a.n),
                    data={"radius": a.radii.copy(), "id": a.ids.astype(float)})
        group.addFile(filepath=name + ".vtu", sim_time=0.0)
    group.save()
    if res.peak_pairs.shape[0]:
        ia = a.index_of(res.peak_pairs[:, 0])
        ib = a.index_of(res.peak_pairs[:, 1])
        seg = np.empty((2 * ia.size, 2))
        seg[0::2] = a.positions[ia]
        seg[1::2] = a.positions[ib]
        linesToVTK(str(folder / "contacts"), seg[:, 0].copy(), seg[:, 1].copy(), np.zeros(seg.shape[0]),
                   cellData={"peak_normal_force": res.peak_normal.copy(), "time_of_peak": res.peak_time.copy()})
    return folder


def active_until(t: np.ndarray, forces: np.ndarray, level: float = 0.01) -> float:
    """End of the activity: the last time any force is above ``level`` of the largest, plus a tenth (for axes)."""
    f = np.asarray(forces, float).reshape(t.size, -1)
    top = f.max(initial=0.0)
    if not top > 0:
        return float(t[-1])
    last = t[np.nonzero((f > level * top).any(axis=1))[0][-1]]
    return float(min(t[-1], last + 0.1 * (last - t[0]) + (t[1] - t[0] if t.size > 1 else 0.0)))


def plot_histories(res: SimulationResult, path: Path, pairs=None, n_max: int = 8):
    """Contact normal force vs time for the chosen pairs (default: the highest peaks)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    if res.contact_time.size and res.contact_pairs.shape[0]:
        if pairs is None:
            order = np.argsort(-res.contact_normal.max(axis=0))[:n_max]
        else:
            want = {tuple(sorted(map(int, p))) for p in pairs}
            order = [k for k, p in enumerate(res.contact_pairs) if tuple(sorted(map(int, p))) in want]
        for k in order:
            a, b = res.contact_pairs[k]
            ax.plot(res.contact_time * 1e6, res.contact_normal[:, k], label=f"{a}-{b}")
        ax.legend(fontsize=7, ncol=2, title="contact (disk ids)")
        end = active_until(res.contact_time, res.contact_normal[:, order])
        if end > 0:
            ax.set_xlim(0.0, end * 1e6)
    ax.set_xlabel("time (us)")
    ax.set_ylabel("contact normal force (N)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, dpi=120))
    return fig
