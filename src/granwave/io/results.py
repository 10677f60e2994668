"""Writing a run's results: netCDF (xarray), summary.json, VTK for ParaView, a force plot."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import xarray as xr

import granwave
from granwave.results import SimulationResult
from granwave.files import atomic_write


def to_dataset(res: SimulationResult) -> xr.Dataset:
    """The result as an xarray Dataset with units and metadata (CF-style attributes)."""
    a = res.assembly
    ds = xr.Dataset(
        coords={
            "disk": ("disk", a.ids, {"long_name": "disk id from the assembly"}),
            "contact": ("contact", np.arange(res.contact_pairs.shape[0]),
                        {"long_name": "recorded contact, ordered by (disk_a, disk_b) ascending, disk_a < disk_b"}),
            "time": ("time", res.contact_time, {"units": "s", "long_name": "time of contact record"}),
            "peak_contact": ("peak_contact", np.arange(res.peak_pairs.shape[0]),
                             {"long_name": "contact that closed, ordered by (disk_a, disk_b) ascending as in "
                                           "summary.json"}),
            "wall_contact": ("wall_contact", np.arange(res.wall_peak_pairs.shape[0]),
                             {"long_name": "disk-wall contact that closed"}),
            "recorded_wall_contact": ("recorded_wall_contact", np.arange(res.wall_contact_pairs.shape[0]),
                                      {"long_name": "disk-wall contact that carried force at a recorded time, "
                                                    "ordered by (disk, wall) ascending"}),
        },
        attrs={"title": "granwave distinct element run", "granwave_version": granwave.__version__,
               "conventions": "SI units; contact normal force >= 0 (compression)",
               "parameters": json.dumps(res.parameters),
               "materials": json.dumps([asdict(m) for m in a.materials]),
               "pulses": json.dumps([] if res.loading is None else [
                   {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(pl).items()
                    if k != "table"} | {"table": None if pl.table is None else [list(map(float, c)) for c in pl.table]}
                   for pl in res.loading.pulses])},
    )
    ds["x"] = ("disk", a.positions[:, 0], {"units": "m", "long_name": "initial x of disk centre"})
    ds["y"] = ("disk", a.positions[:, 1], {"units": "m", "long_name": "initial y of disk centre"})
    ds["radius"] = ("disk", a.radii, {"units": "m"})
    ds["thickness"] = ("disk", a.thickness, {"units": "m"})
    ds["material"] = ("disk", np.array([a.materials[m].name for m in a.material]))
    ds["disk_a"] = ("contact", res.contact_pairs[:, 0])
    ds["disk_b"] = ("contact", res.contact_pairs[:, 1])
    ds["normal_force"] = (("time", "contact"), res.contact_normal,
                          {"units": "N", "long_name": "contact normal force"})
    ds["tangential_force"] = (("time", "contact"), res.contact_tangential,
                              {"units": "N", "long_name": "contact tangential force (along t = (n_y, -n_x))"})
    ds["peak_disk_a"] = ("peak_contact", res.peak_pairs[:, 0])
    ds["peak_disk_b"] = ("peak_contact", res.peak_pairs[:, 1])
    ds["peak_normal_force"] = ("peak_contact", res.peak_normal, {"units": "N"})
    ds["time_of_peak"] = ("peak_contact", res.peak_time, {"units": "s"})
    ds["wall_contact_disk"] = ("wall_contact", res.wall_peak_pairs[:, 0])
    ds["wall_contact_wall"] = ("wall_contact", res.wall_peak_pairs[:, 1],
                               {"long_name": "wall index, in the order the walls were given"})
    ds["wall_peak_normal_force"] = ("wall_contact", res.wall_peak_normal, {"units": "N"})
    ds["wall_time_of_peak"] = ("wall_contact", res.wall_peak_time, {"units": "s"})
    nt, nw = res.contact_time.size, res.wall_contact_pairs.shape[0]
    ds["recorded_wall_disk"] = ("recorded_wall_contact", res.wall_contact_pairs[:, 0])
    ds["recorded_wall_wall"] = ("recorded_wall_contact", res.wall_contact_pairs[:, 1],
                                {"long_name": "wall index, in the order the walls were given"})
    ds["wall_normal_force"] = (("time", "recorded_wall_contact"), res.wall_contact_normal.reshape(nt, nw),
                               {"units": "N", "long_name": "disk-wall normal force (>= 0: compression)"})
    ds["wall_tangential_force"] = (("time", "recorded_wall_contact"), res.wall_contact_tangential.reshape(nt, nw),
                                   {"units": "N", "long_name": "disk-wall tangential force (along t = (n_y, -n_x))"})
    ds["wall_direction"] = (("time", "recorded_wall_contact", "xy"), res.wall_contact_direction.reshape(nt, nw, 2),
                            {"long_name": "unit vector n from the disk centre to the wall ((0, 0) while open); "
                                          "the force on the disk is -(F_n n + F_t t) at centre + R n"})
    if res.disk_time.size:
        ds = ds.assign_coords(disk_time=("disk_time", res.disk_time, {"units": "s"}),
                              recorded_disk=("recorded_disk", res.disk_ids))
        ds["position"] = (("disk_time", "recorded_disk", "xy"), res.disk_position, {"units": "m"})
        ds["velocity"] = (("disk_time", "recorded_disk", "xy"), res.disk_velocity, {"units": "m/s"})
        ds["spin"] = (("disk_time", "recorded_disk"), res.disk_omega, {"units": "rad/s"})
        ds["rotation"] = (("disk_time", "recorded_disk"), res.disk_rotation, {"units": "rad"})
    if res.energy_time.size:
        ds = ds.assign_coords(energy_time=("energy_time", res.energy_time, {"units": "s"}))
        for k, v in res.energy.items():
            ds[f"energy_{k}"] = ("energy_time", v, {"units": "J"})
    return ds


def load(path: str | Path) -> SimulationResult:
    """A result back from its results.nc (for rendering, analysis, figures)."""
    from granwave.assembly.core import Assembly
    from granwave.dem.loads import Loading, Pulse
    from granwave.materials import Material

    path = Path(path)
    if path.is_dir():
        path = path / "results.nc"
    if not path.is_file():
        raise ValueError(f"{path}: no such results file; give a run's folder (granwave run --out) or its results.nc")
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a granwave results file ({exc})") from None
    mats = [Material(**m) for m in json.loads(ds.attrs["materials"])]
    names = [m.name for m in mats]
    a = Assembly(np.stack([ds.x.values, ds.y.values], 1), ds.radius.values, ds.thickness.values,
                 np.array([names.index(str(n)) for n in ds.material.values]), mats, ds.disk.values)
    pulses = []
    for pl in json.loads(ds.attrs["pulses"]):
        table = pl.pop("table")
        pulses.append(Pulse(**pl, table=None if table is None else tuple(np.array(c) for c in table)))
    has_disk = "position" in ds

    def wall(name):  # files written before wall contacts were recorded have none
        return ds[name].values if name in ds else np.zeros(0)

    has_energy = "energy_time" in ds.coords
    nt = ds.time.size
    has_walls = "wall_normal_force" in ds      # files written before wall histories were recorded have none
    return SimulationResult(
        contact_pairs=np.stack([ds.disk_a.values, ds.disk_b.values], 1), contact_time=ds.time.values,
        contact_normal=ds.normal_force.values, contact_tangential=ds.tangential_force.values,
        peak_pairs=np.stack([ds.peak_disk_a.values, ds.peak_disk_b.values], 1),
        peak_normal=ds.peak_normal_force.values, peak_time=ds.time_of_peak.values,
        wall_peak_pairs=np.stack([wall("wall_contact_disk"), wall("wall_contact_wall")], 1).astype(np.int64),
        wall_peak_normal=wall("wall_peak_normal_force"), wall_peak_time=wall("wall_time_of_peak"),
        disk_ids=ds.recorded_disk.values if has_disk else np.zeros(0, np.int64),
        disk_time=ds.disk_time.values if has_disk else np.zeros(0),
        disk_position=ds.position.values if has_disk else np.zeros((0, 0, 2)),
        disk_velocity=ds.velocity.values if has_disk else np.zeros((0, 0, 2)),
        disk_omega=ds.spin.values if has_disk else np.zeros((0, 0)),
        disk_rotation=ds.rotation.values if has_disk else np.zeros((0, 0)),
        energy_time=ds.energy_time.values if has_energy else np.zeros(0),
        energy={k.removeprefix("energy_"): ds[k].values for k in ds.data_vars if k.startswith("energy_")},
        assembly=a, parameters=json.loads(ds.attrs["parameters"]), loading=Loading(pulses=pulses),
        wall_contact_pairs=np.stack([ds.recorded_wall_disk.values, ds.recorded_wall_wall.values], 1).astype(np.int64)
        if has_walls else np.zeros((0, 2), np.int64),
        wall_contact_normal=ds.wall_normal_force.values if has_walls else np.zeros((nt, 0)),
        wall_contact_tangential=ds.wall_tangential_force.values if has_walls else np.zeros((nt, 0)),
        wall_contact_direction=ds.wall_direction.values if has_walls else np.zeros((nt, 0, 2)))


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
    ds = to_dataset(res)
    paths["results"] = out / "results.nc"
    atomic_write(paths["results"], lambda p: ds.to_netcdf(p, engine="h5netcdf"))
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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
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
    plt.close(fig)
