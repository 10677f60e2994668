"""What a run recorded: contact and disk histories, peaks, the energy budget (SI, user disk ids).

:class:`SimulationResult` is a thin object over one :class:`xarray.Dataset` with the layout of
``results.nc``; the engine, the LAMMPS import and a restored checkpoint all build it through the
same constructor.  Engine-free: analysis, the camera, the report and readers of ``results.nc`` use it
without loading numba.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

if TYPE_CHECKING:
    from granwave.assembly.core import Assembly
    from granwave.dem.loads import Loading

# keyword fields of the constructor that are arrays, with their empty value
_EMPTY = {
    "wall_contact_pairs": lambda nt: np.zeros((0, 2), np.int64),
    "wall_contact_normal": lambda nt: np.zeros((nt, 0)),
    "wall_contact_tangential": lambda nt: np.zeros((nt, 0)),
    "wall_contact_direction": lambda nt: np.zeros((nt, 0, 2)),
}


def parabola_vertex(before, at, after):
    """The vertex of the parabola through three equally spaced samples around a maximum: its offset from the
    middle sample, in steps (within half a step), and its height; (0, ``at``) where the samples do not curve
    down (a flat top, a missing neighbour given as NaN).  Vectorised over arrays of samples."""
    before, at, after = (np.asarray(v, float) for v in (before, at, after))
    den = before - 2 * at + after
    ok = np.isfinite(den) & (den < 0)
    safe = np.where(ok, den, -1.0)
    shift = np.where(ok, 0.5 * (before - after) / safe, 0.0)
    return shift, at - np.where(ok, 0.125 * (before - after) ** 2 / safe, 0.0)


def parabolic_peak_times(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Time of the maximum of each column of sampled f (rows at times t), refined by a parabola through the
    three samples around it.

    On equal steps the vertex lies within half a step of the largest sample; at the ends
    of the record, or on a flat top, the sample's own time.
    """
    t = np.asarray(t, float)
    f = np.asarray(f, float).reshape(t.size, -1)
    k = np.argmax(f, axis=0)
    col = np.arange(f.shape[1])
    before, after = np.maximum(k - 1, 0), np.minimum(k + 1, t.size - 1)
    shift, _ = parabola_vertex(f[before, col], f[k, col], f[after, col])
    return np.where((k > 0) & (k < t.size - 1), t[k] + shift * (t[after] - t[k]), t[k])


def parabolic_peak_time(t: np.ndarray, f: np.ndarray) -> float:
    """:func:`parabolic_peak_times` of one sampled history."""
    return float(parabolic_peak_times(t, f)[0])


def _pulses_json(loading) -> str:
    if loading is None:
        return "[]"
    return json.dumps([
        {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(pl).items() if k != "table"}
        | {"table": None if pl.table is None else [list(map(float, c)) for c in pl.table]}
        for pl in loading.pulses])


class SimulationResult:
    """Everything a run recorded, in the user's disk ids (SI units), over one Dataset (``.dataset``).

    Built from arrays by keyword (the names below are also its attributes), or from a Dataset
    with :meth:`from_dataset` / :meth:`open`.  Disk-wall histories (``wall_contact_*``, at
    ``contact_time``) hold every disk-wall contact that carried force, by (disk id, wall)
    ascending; the force on the disk is -(F_n n + F_t t) at the rim point centre + R n, n the unit
    vector from its centre to the wall ((0, 0) while open), t = (n_y, -n_x).
    """

    def __init__(self, *, contact_pairs, contact_time, contact_normal, contact_tangential, peak_pairs, peak_normal,
                 peak_time, wall_peak_pairs, wall_peak_normal, wall_peak_time, disk_ids, disk_time, disk_position,
                 disk_velocity, disk_omega, disk_rotation, energy_time, energy, assembly: Assembly, parameters: dict,
                 loading: Loading | None = None, **walls):
        import granwave

        unknown = set(walls) - set(_EMPTY)
        if unknown:
            raise TypeError(f"SimulationResult: unknown fields {sorted(unknown)}")
        nt = np.asarray(contact_time).size
        w = {k: np.asarray(walls[k]) if k in walls else make(nt) for k, make in _EMPTY.items()}
        a = assembly
        pairs = np.asarray(contact_pairs, np.int64).reshape(-1, 2)
        peaks = np.asarray(peak_pairs, np.int64).reshape(-1, 2)
        wpeaks = np.asarray(wall_peak_pairs, np.int64).reshape(-1, 2)
        wrec = w["wall_contact_pairs"].astype(np.int64).reshape(-1, 2)
        nw = wrec.shape[0]
        coords = {
            "disk": ("disk", a.ids, {"long_name": "disk id from the assembly"}),
            "contact": ("contact", np.arange(pairs.shape[0]),
                        {"long_name": "recorded contact, ordered by (disk_a, disk_b) ascending, disk_a < disk_b"}),
            "time": ("time", np.asarray(contact_time, float), {"units": "s", "long_name": "time of contact record"}),
            "peak_contact": ("peak_contact", np.arange(peaks.shape[0]),
                             {"long_name": "contact that closed, ordered by (disk_a, disk_b) ascending as in "
                                           "summary.json"}),
            "wall_contact": ("wall_contact", np.arange(wpeaks.shape[0]), {"long_name": "disk-wall contact that closed"}),
            "recorded_wall_contact": ("recorded_wall_contact", np.arange(nw),
                                      {"long_name": "disk-wall contact that carried force at a recorded time, "
                                                    "ordered by (disk, wall) ascending"}),
        }
        v = {}  # one Dataset call: assigning variables one by one aligns them each time (ms apiece)
        v["x"] = ("disk", a.positions[:, 0], {"units": "m", "long_name": "initial x of disk centre"})
        v["y"] = ("disk", a.positions[:, 1], {"units": "m", "long_name": "initial y of disk centre"})
        v["radius"] = ("disk", a.radii, {"units": "m"})
        v["thickness"] = ("disk", a.thickness, {"units": "m"})
        v["material"] = ("disk", np.array([a.materials[m].name for m in a.material]))
        v["disk_a"] = ("contact", pairs[:, 0])
        v["disk_b"] = ("contact", pairs[:, 1])
        c = pairs.shape[0]
        v["normal_force"] = (("time", "contact"), np.asarray(contact_normal, float).reshape(nt, c),
                             {"units": "N", "long_name": "contact normal force"})
        v["tangential_force"] = (("time", "contact"), np.asarray(contact_tangential, float).reshape(nt, c),
                                 {"units": "N", "long_name": "contact tangential force (along t = (n_y, -n_x))"})
        v["peak_disk_a"] = ("peak_contact", peaks[:, 0])
        v["peak_disk_b"] = ("peak_contact", peaks[:, 1])
        v["peak_normal_force"] = ("peak_contact", np.asarray(peak_normal, float), {"units": "N"})
        v["time_of_peak"] = ("peak_contact", np.asarray(peak_time, float), {"units": "s"})
        v["wall_contact_disk"] = ("wall_contact", wpeaks[:, 0])
        v["wall_contact_wall"] = ("wall_contact", wpeaks[:, 1],
                                  {"long_name": "wall index, in the order the walls were given"})
        v["wall_peak_normal_force"] = ("wall_contact", np.asarray(wall_peak_normal, float), {"units": "N"})
        v["wall_time_of_peak"] = ("wall_contact", np.asarray(wall_peak_time, float), {"units": "s"})
        v["recorded_wall_disk"] = ("recorded_wall_contact", wrec[:, 0])
        v["recorded_wall_wall"] = ("recorded_wall_contact", wrec[:, 1],
                                   {"long_name": "wall index, in the order the walls were given"})
        v["wall_normal_force"] = (("time", "recorded_wall_contact"), w["wall_contact_normal"].reshape(nt, nw),
                                  {"units": "N", "long_name": "disk-wall normal force (>= 0: compression)"})
        v["wall_tangential_force"] = (("time", "recorded_wall_contact"),
                                      w["wall_contact_tangential"].reshape(nt, nw),
                                      {"units": "N", "long_name": "disk-wall tangential force (along t = (n_y, -n_x))"})
        v["wall_direction"] = (("time", "recorded_wall_contact", "xy"), w["wall_contact_direction"].reshape(nt, nw, 2),
                               {"long_name": "unit vector n from the disk centre to the wall ((0, 0) while open); "
                                             "the force on the disk is -(F_n n + F_t t) at centre + R n"})
        disk_time = np.asarray(disk_time, float)
        if disk_time.size:
            nd = np.asarray(disk_ids).size
            coords["disk_time"] = ("disk_time", disk_time, {"units": "s"})
            coords["recorded_disk"] = ("recorded_disk", np.asarray(disk_ids, np.int64))
            v["position"] = (("disk_time", "recorded_disk", "xy"), np.asarray(disk_position).reshape(-1, nd, 2),
                             {"units": "m"})
            v["velocity"] = (("disk_time", "recorded_disk", "xy"), np.asarray(disk_velocity).reshape(-1, nd, 2),
                             {"units": "m/s"})
            v["spin"] = (("disk_time", "recorded_disk"), np.asarray(disk_omega).reshape(-1, nd), {"units": "rad/s"})
            v["rotation"] = (("disk_time", "recorded_disk"), np.asarray(disk_rotation).reshape(-1, nd),
                             {"units": "rad"})
        energy_time = np.asarray(energy_time, float)
        if energy_time.size:
            coords["energy_time"] = ("energy_time", energy_time, {"units": "s"})
            for k, e in energy.items():
                v[f"energy_{k}"] = ("energy_time", np.asarray(e, float), {"units": "J"})
        attrs = {"title": "granwave distinct element run", "granwave_version": granwave.__version__,
                 "conventions": "SI units; contact normal force >= 0 (compression)",
                 "parameters": json.dumps(parameters), "materials": json.dumps([asdict(m) for m in a.materials]),
                 "pulses": _pulses_json(loading)}
        # the Dataset is built on first use: a fit or a sweep reads a few arrays of thousands of results, and
        # building one costs ~5 ms, several times a small run
        self._dataset, self._parts, self._arrays = None, (v, coords, attrs), {}
        self.assembly, self.loading = assembly, loading

    @classmethod
    def from_dataset(cls, ds: xr.Dataset, assembly: Assembly | None = None,
                     loading: Loading | None = None) -> SimulationResult:
        """A result over an existing Dataset of this layout; the assembly and pulses are rebuilt from it
        unless given."""
        self = cls.__new__(cls)
        self.dataset = ds
        self.assembly = assembly if assembly is not None else _assembly_of(ds)
        self.loading = loading if loading is not None else _loading_of(ds)
        return self

    @classmethod
    def open(cls, path: str | Path) -> SimulationResult:
        """A result back from its results.nc (or the run folder holding it)."""
        path = Path(path)
        if path.is_dir():
            path = path / "results.nc"
        if not path.is_file():
            raise ValueError(f"{path}: no such results file; give a run's folder (granwave run --out) or its results.nc")
        try:
            ds = xr.load_dataset(path, engine="h5netcdf")
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a granwave results file ({exc})") from None
        if "normal_force" not in ds or "materials" not in ds.attrs:
            raise ValueError(f"{path}: not a granwave results file (no contact forces or materials in it)")
        if "wall_normal_force" not in ds:       # files written before wall histories were recorded have none
            nt = ds.sizes["time"]
            ds = ds.assign_coords(recorded_wall_contact=("recorded_wall_contact", np.zeros(0, np.int64)))
            ds["recorded_wall_disk"] = ("recorded_wall_contact", np.zeros(0, np.int64))
            ds["recorded_wall_wall"] = ("recorded_wall_contact", np.zeros(0, np.int64))
            ds["wall_normal_force"] = (("time", "recorded_wall_contact"), np.zeros((nt, 0)))
            ds["wall_tangential_force"] = (("time", "recorded_wall_contact"), np.zeros((nt, 0)))
            ds["wall_direction"] = (("time", "recorded_wall_contact", "xy"), np.zeros((nt, 0, 2)))
        return cls.from_dataset(ds)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write ``results.nc`` (netCDF4/HDF5) atomically."""
        from granwave.files import atomic_write

        path = Path(path)
        atomic_write(path, lambda p: self.dataset.to_netcdf(p, engine="h5netcdf"))
        return path

    _VARIABLES = {"contact_normal": "normal_force", "contact_tangential": "tangential_force",
                  "wall_contact_normal": "wall_normal_force", "wall_contact_tangential": "wall_tangential_force",
                  "wall_contact_direction": "wall_direction", "peak_normal": "peak_normal_force",
                  "peak_time": "time_of_peak", "disk_position": "position", "disk_velocity": "velocity"}

    def replace(self, **arrays) -> SimulationResult:
        """A copy with some histories replaced by arrays of the same shape (e.g. increments since t = 0)."""
        unknown = set(arrays) - set(self._VARIABLES)
        if unknown:
            raise TypeError(f"SimulationResult.replace: cannot replace {sorted(unknown)}; it replaces "
                            f"{sorted(self._VARIABLES)}")
        ds = self.dataset.copy()
        for name, value in arrays.items():
            var = self._VARIABLES[name]
            ds[var] = (ds[var].dims, np.asarray(value, float).reshape(ds[var].shape), ds[var].attrs)
        return SimulationResult.from_dataset(ds, self.assembly, self.loading)

    # ---------------------------------------------------------------- the arrays, by their historic names
    @property
    def dataset(self) -> xr.Dataset:
        if self._dataset is None:
            v, coords, attrs = self._parts
            self._dataset, self._parts = xr.Dataset(v, coords=coords, attrs=attrs), None
        return self._dataset

    @dataset.setter
    def dataset(self, ds: xr.Dataset) -> None:
        self._dataset, self._parts = ds, None
        self._arrays = {}       # numpy views of its variables: an xarray lookup costs ~60 us, readers loop

    def _v(self, name, empty_shape=(0,), dtype=float):
        got = self._arrays.get(name)
        if got is None:
            if self._parts is not None:         # not built yet: the array it would hold
                v, coords, _ = self._parts
                entry = v.get(name, coords.get(name))
                got = np.zeros(empty_shape, dtype) if entry is None else np.asarray(entry[1])
            else:
                ds = self._dataset
                got = ds[name].values if name in ds else np.zeros(empty_shape, dtype)
            self._arrays[name] = got
        return got

    def _names(self):
        return self._parts[0] if self._parts is not None else self._dataset.data_vars

    def _attrs(self) -> dict:
        return self._parts[2] if self._parts is not None else self._dataset.attrs

    def _pair(self, a: str, b: str) -> np.ndarray:
        key = (a, b)
        got = self._arrays.get(key)
        if got is None:
            got = self._arrays[key] = np.stack([self._v(a, dtype=np.int64), self._v(b, dtype=np.int64)], 1)
        return got

    @cached_property
    def parameters(self) -> dict:
        return json.loads(self._attrs()["parameters"])

    @property
    def contact_pairs(self) -> np.ndarray:
        return self._pair("disk_a", "disk_b")

    @property
    def contact_time(self) -> np.ndarray:
        return self._v("time")

    @property
    def contact_normal(self) -> np.ndarray:
        return self._v("normal_force")

    @property
    def contact_tangential(self) -> np.ndarray:
        return self._v("tangential_force")

    @property
    def peak_pairs(self) -> np.ndarray:
        return self._pair("peak_disk_a", "peak_disk_b")

    @property
    def peak_normal(self) -> np.ndarray:
        return self._v("peak_normal_force")

    @property
    def peak_time(self) -> np.ndarray:
        return self._v("time_of_peak")

    @property
    def wall_peak_pairs(self) -> np.ndarray:
        return self._pair("wall_contact_disk", "wall_contact_wall")

    @property
    def wall_peak_normal(self) -> np.ndarray:
        return self._v("wall_peak_normal_force")

    @property
    def wall_peak_time(self) -> np.ndarray:
        return self._v("wall_time_of_peak")

    @property
    def wall_contact_pairs(self) -> np.ndarray:
        return self._pair("recorded_wall_disk", "recorded_wall_wall")

    @property
    def wall_contact_normal(self) -> np.ndarray:
        return self._v("wall_normal_force")

    @property
    def wall_contact_tangential(self) -> np.ndarray:
        return self._v("wall_tangential_force")

    @property
    def wall_contact_direction(self) -> np.ndarray:
        return self._v("wall_direction")

    @property
    def disk_ids(self) -> np.ndarray:
        return self._v("recorded_disk", dtype=np.int64)

    @property
    def disk_time(self) -> np.ndarray:
        return self._v("disk_time")

    @property
    def disk_position(self) -> np.ndarray:
        return self._v("position", (0, 0, 2))

    @property
    def disk_velocity(self) -> np.ndarray:
        return self._v("velocity", (0, 0, 2))

    @property
    def disk_omega(self) -> np.ndarray:
        return self._v("spin", (0, 0))

    @property
    def disk_rotation(self) -> np.ndarray:
        return self._v("rotation", (0, 0))

    @property
    def energy_time(self) -> np.ndarray:
        return self._v("energy_time")

    @property
    def energy(self) -> dict[str, np.ndarray]:
        return {k.removeprefix("energy_"): self._v(k) for k in self._names() if k.startswith("energy_")}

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


def _assembly_of(ds: xr.Dataset) -> Assembly:
    from granwave.assembly.core import Assembly
    from granwave.materials import Material

    mats = [Material(**m) for m in json.loads(ds.attrs["materials"])]
    names = [m.name for m in mats]
    return Assembly(np.stack([ds.x.values, ds.y.values], 1), ds.radius.values, ds.thickness.values,
                    np.array([names.index(str(n)) for n in ds.material.values]), mats, ds.disk.values)


def _loading_of(ds: xr.Dataset) -> Loading:
    from granwave.dem.loads import Loading, Pulse

    pulses = []
    for pl in json.loads(ds.attrs.get("pulses", "[]")):
        table = pl.pop("table")
        pulses.append(Pulse(**pl, table=None if table is None else tuple(np.array(c) for c in table)))
    return Loading(pulses=pulses)
