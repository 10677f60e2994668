"""Parameter sweeps: a family of scenario runs on dask.distributed, gathered into one xarray table.

A sweep file (TOML, docs/sweep.md) holds a base scenario, a grid over any
scenario fields (dotted names, e.g. ``assembly.theta1``, ``load.0.peak``), an
optional random sample over others (``[sample]``: replicates drawn from uniform
ranges or lists, the same draws at every grid point), and the measurements to
gather.  Each point runs in its own folder ``points/<hash>/`` named by the
hash of what makes it: its scenario (every field in SI and the files it reads) and
the ``[measure]`` table, so a changed or fixed measure runs the points again; it writes what
``granwave run`` writes plus ``measurements.json`` last; a point whose
``measurements.json`` exists is complete and is skipped when the sweep runs
again.  ``table.nc`` has the grid fields (and ``sample``) as dimensions, the
sampled values as coordinates along ``sample``, and the measurements as
variables.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from granwave.files import read_toml
from granwave.io import scenario as scn


class SweepError(ValueError):
    """A sweep file that cannot be run, with the field and the fix."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Uniform(_Strict):
    low: float
    high: float

    @model_validator(mode="after")
    def _order(self):
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high - self.low < np.inf):
            raise ValueError(f"low = {self.low}, high = {self.high}: give a finite range to draw from")
        if not self.high > self.low:
            raise ValueError(f"high = {self.high} must be greater than low = {self.low}")
        return self


class SampleSpec(_Strict):
    n: int = Field(..., ge=1, description="replicates at every grid point")
    seed: int = 0
    fields: dict[str, Uniform | list] = {}


Contact = str | tuple[int, int]          # a tag naming two disks, or two disk ids
Chain = str | list[int]                  # a tag naming a chain of disks, or disk ids


class MeasureSpec(_Strict):
    contacts: dict[str, Contact] = {}
    ratios: dict[str, tuple[str, str]] = {}
    paths: dict[str, Chain] = {}
    front_speed: bool = True

    @model_validator(mode="after")
    def _ratios_name_contacts(self):
        for name, (num, den) in self.ratios.items():
            for c in (num, den):
                if c not in self.contacts:
                    raise ValueError(f"ratios.{name}: {c!r} is not in [measure.contacts] "
                                     f"({', '.join(self.contacts) or 'none given'}); name it there first")
        return self


class SweepSpec(_Strict):
    scenario: str | None = None
    base: dict = {}
    grid: dict[str, list] = {}
    sample: SampleSpec | None = None
    measure: MeasureSpec = MeasureSpec()

    @model_validator(mode="after")
    def _something(self):
        if self.scenario and self.base:
            raise ValueError("give the base scenario either as scenario = 'file.toml' or as [base], not both")
        if not self.grid and self.sample is None:
            raise ValueError("nothing to sweep: add [grid] (field = [values]) or [sample]")
        for k, v in self.grid.items():
            if not v:
                raise ValueError(f"grid.{k} is empty: give at least one value")
        both = set(self.grid) & set(self.sample.fields if self.sample else {})
        if both:
            raise ValueError(f"{sorted(both)[0]} is both in [grid] and in [sample.fields]: keep it in one")
        return self


@dataclass
class Sweep:
    """A sweep file read and checked: the base scenario (raw TOML data), the grid, the sample."""

    spec: SweepSpec
    base_data: dict
    base_dir: Path
    points: list[dict] = field(default_factory=list)      # per point: {"index": (..), "values": {field: raw}}

    @property
    def grid_fields(self) -> list[str]:
        return list(self.spec.grid)

    @property
    def sample_fields(self) -> list[str]:
        return list(self.spec.sample.fields) if self.spec.sample else []


def _format(err: ValidationError, where: str) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        msg = "is not a known field (docs/sweep.md lists the fields)"
    return f"{where} field {loc or '(top)'}: {msg}"


def set_field(data: dict, dotted: str, value) -> None:
    """Set ``a.b.0.c`` in nested TOML data (dicts, and lists indexed by number); missing tables are made."""
    keys = dotted.split(".")
    node = data
    for k, nxt in zip(keys[:-1], keys[1:]):
        if isinstance(node, list):
            if not k.isdigit() or int(k) >= len(node):
                raise SweepError(f"sweep field {dotted}: {k!r} is not an index of the base scenario's list "
                                 f"(it has {len(node)} entries)")
            node = node[int(k)]
        else:
            node = node.setdefault(k, [] if nxt.isdigit() else {})
    last = keys[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise SweepError(f"sweep field {dotted}: {last!r} is not an index of the base scenario's list")
        node[int(last)] = value
    else:
        node[last] = value


def get_si(sc: scn.Scenario, dotted: str) -> float:
    """The value of a dotted field in a parsed scenario (SI), as a number for the table."""
    node = sc
    for k in dotted.split("."):
        node = node[int(k)] if isinstance(node, list) else getattr(node, k)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise SweepError(f"sweep field {dotted}: its value {node!r} is not a number; sweep numeric fields "
                         "(or give the alternatives as numbers, e.g. seeds)")
    return float(node)


def load(path: str | Path) -> Sweep:
    """Read a sweep file, check every point's scenario (fields and units) and list the points."""
    path = Path(path)
    raw = read_toml(path, "sweep file", SweepError)
    sample = raw.get("sample")
    if isinstance(sample, dict):       # [sample] n, seed and the sampled fields side by side
        raw["sample"] = {k: v for k, v in sample.items() if k in ("n", "seed")} | {
            "fields": {k: v for k, v in sample.items() if k not in ("n", "seed")}}
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as exc:
        raise SweepError(_format(exc, "sweep")) from None
    base_dir = path.parent
    if spec.scenario:
        base_data = read_toml(base_dir / spec.scenario, "the sweep's scenario", SweepError)
        base_dir = (base_dir / spec.scenario).parent
    else:
        base_data = spec.base
    sw = Sweep(spec, base_data, base_dir)
    draws = _draws(spec.sample)
    grids = [list(enumerate(v)) for v in spec.grid.values()]
    for combo in itertools.product(*grids) if grids else [()]:
        for s, drawn in enumerate(draws):
            values = {k: v for k, (_, v) in zip(spec.grid, combo)} | drawn
            index = tuple(i for i, _ in combo) + ((s,) if spec.sample else ())
            sw.points.append({"index": index, "values": values})
    for p in sw.points:
        point_scenario(sw, p)          # every field name and unit checked before any run
    return sw


def _draws(sample: SampleSpec | None) -> list[dict]:
    """The sample's replicates: uniform draws or choices from a list, one generator seeded once."""
    if sample is None:
        return [{}]
    rng = np.random.default_rng(sample.seed)
    cols = {}
    for k, dist in sample.fields.items():
        if isinstance(dist, Uniform):
            cols[k] = rng.uniform(dist.low, dist.high, sample.n).tolist()
        else:
            if not dist:
                raise SweepError(f"sweep field sample.{k}: the list of choices is empty")
            cols[k] = [dist[i] for i in rng.integers(0, len(dist), sample.n)]
    return [{k: v[s] for k, v in cols.items()} for s in range(sample.n)]


def point_scenario(sw: Sweep, point: dict) -> scn.Scenario:
    data = copy.deepcopy(sw.base_data)
    for k, v in point["values"].items():
        set_field(data, k, v)
    try:
        return scn.parse(data)
    except scn.ScenarioError as exc:
        at = ", ".join(f"{k} = {v!r}" for k, v in point["values"].items())
        raise SweepError(f"sweep point {at}: {exc}") from None


def point_key(sw: Sweep, point: dict) -> str:
    """The point's folder name: the hash of its scenario (fields in SI and the contents of its files) and of the
    sweep's measures, so that a folder measured otherwise is never taken as this point's."""
    scenario = scn.fingerprint(point_scenario(sw, point), sw.base_dir)["scenario_sha256"]
    measures = sw.spec.measure.model_dump_json()
    return hashlib.sha256(f"{scenario} {measures}".encode()).hexdigest()[:16]


# ----------------------------------------------------------------- one point (runs on a worker)

def _pair(assembly, ref, where: str) -> tuple[int, int]:
    ids = scn.disk_ids([ref] if isinstance(ref, str) else list(ref), assembly, where)
    if len(ids) != 2:
        raise scn.ScenarioError(f"sweep field {where}: {ref!r} names {len(ids)} disks; a contact needs two")
    return int(ids[0]), int(ids[1])


def measure(res, assembly, spec: MeasureSpec) -> dict:
    """The per-run measurements: contact peaks, transfer ratios, peaks and speeds along paths, the front speed."""
    from granwave.analysis import waves

    out: dict = {}
    peaks = {}
    for name, ref in spec.contacts.items():
        peaks[name] = res.peak(*_pair(assembly, ref, f"measure.contacts.{name}"))[0]
        out[f"peak_{name}"] = peaks[name]
    for name, (num, den) in spec.ratios.items():
        out[f"ratio_{name}"] = peaks[num] / peaks[den] if peaks[den] > 0 else float("nan")
    for name, ref in spec.paths.items():
        chain = scn.disk_ids([ref] if isinstance(ref, str) else list(ref), assembly, f"measure.paths.{name}")
        out[f"path_peaks_{name}"] = waves.peaks_of(res, waves.chain_contacts(chain)).tolist()
        try:
            out[f"path_speed_{name}"] = waves.path_fit(res, chain, skip=0, stop=0).speed
        except (ValueError, KeyError):        # too few contacts loaded or recorded for a line
            out[f"path_speed_{name}"] = float("nan")
    if spec.front_speed:
        try:
            pulse = res.loading.pulses[0]
            out["front_speed"] = waves.front_fit(res, pulse.direction).speed
        except (IndexError, ValueError):
            out["front_speed"] = float("nan")
    return out


def run_point(scenario_data: dict, base_dir: str, spec_json: str, folder: str) -> dict:
    """Run one point in ``folder`` (results as `granwave run` writes them), then write measurements.json.

    A scenario the engine refuses is a finished point too: its message goes into
    measurements.json under ``error`` (the same scenario would be refused again).
    """
    from granwave import pipeline
    from granwave.files import atomic_write

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base = Path(base_dir)
    spec = MeasureSpec.model_validate_json(spec_json)
    try:
        sc = scn.parse(scenario_data)
        sim = pipeline.prepare(sc, base)
        sim.run(steps=scn.n_steps(sim, sc))
        res = sim.result()
        result = measure(res, sim.assembly, spec)
    except (ValueError, RuntimeError) as exc:
        result = {"error": " ".join(str(exc).split())}
    else:
        pipeline.write_run(res, folder)
    atomic_write(folder / "scenario.json", lambda p: p.write_text(json.dumps(scenario_data, indent=1)))
    atomic_write(folder / "measurements.json", lambda p: p.write_text(json.dumps(result, indent=1)))
    return result


# ----------------------------------------------------------------- the sweep

def _connect(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=10), None
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {scheduler!r} cannot be reached: {exc}; give the address a "
                             "dask scheduler prints (tcp://host:8786), or leave it out for a local cluster") from None
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    except (RuntimeError, OSError) as exc:
        raise SweepError(f"a local dask cluster of {workers} workers could not start ({exc}); give fewer "
                         "--workers, or --scheduler ADDRESS of a running one") from None
    return Client(cluster), cluster


def dashboard(client) -> str:
    """The dashboard's address, or why there is none (it needs bokeh on the scheduler)."""
    try:
        link = client.dashboard_link
    except KeyError:                       # a scheduler started without bokeh serves no dashboard
        link = None
    return link if link else "none (install bokeh where the scheduler runs for the dask dashboard)"


def run(sw: Sweep, out: str | Path, scheduler: str | None = None, workers: int = 2, progress=None,
        on_start=None) -> tuple[xr.Dataset, int]:
    """Run the sweep's missing points on dask.distributed and gather ``out/table.nc``.

    ``progress(done, total)`` after each point; ``on_start(dashboard_address)``
    once the cluster is up.  Returns the table and the number of points run now.  A point whose
    worker died (dask gave it up: ``KilledWorker``) is lost alone: the others go on, the table
    has it as not completed (``lost`` in its attributes), and running the sweep again runs it.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    keys = [point_key(sw, p) for p in sw.points]
    folders = [out / "points" / k for k in keys]
    todo = [k for k, f in enumerate(folders) if not (f / "measurements.json").is_file()]
    total, done = len(sw.points), len(sw.points) - len(todo)
    if progress:
        progress(done, total)
    lost = 0
    if todo:
        from concurrent.futures import CancelledError

        from dask.distributed import KilledWorker, as_completed

        client, cluster = _connect(scheduler, workers)
        try:
            if on_start:
                on_start(dashboard(client))
            spec_json = sw.spec.measure.model_dump_json()

            def submit(k):
                data = copy.deepcopy(sw.base_data)
                for f, v in sw.points[k]["values"].items():
                    set_field(data, f, v)
                return client.submit(run_point, data, str(sw.base_dir.resolve()), spec_json,
                                     str(folders[k].resolve()), key=f"granwave-point-{keys[k]}")
            # as many points in flight as the cluster has threads: a worker holds only the point it runs, so
            # one that dies takes no queued points with it
            window = max(1, sum(client.nthreads().values()))
            queue = list(todo)
            running = as_completed([submit(k) for k in queue[:window]])
            queue = queue[window:]
            for fut in running:
                if queue:
                    running.add(submit(queue.pop(0)))
                try:
                    fut.result()
                except (KilledWorker, CancelledError):      # its worker died, or the scheduler lost it
                    lost += 1
                    continue
                done += 1
                if progress:
                    progress(done, total)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    table = gather(sw, folders)
    from granwave.files import atomic_write
    atomic_write(out / "table.nc", lambda p: table.to_netcdf(p, engine="h5netcdf"))
    return table, len(todo) - lost


def gather(sw: Sweep, folders: list[Path]) -> xr.Dataset:
    """The table: grid fields (and ``sample``) as dimensions, measurements as variables, NaN where a point failed."""
    results = [json.loads((f / "measurements.json").read_text()) if (f / "measurements.json").is_file() else None
               for f in folders]
    lost = [", ".join(f"{k}={v}" for k, v in p["values"].items()) for p, r in zip(sw.points, results) if r is None]
    results = [{"lost": True} if r is None else r for r in results]
    dims = sw.grid_fields + (["sample"] if sw.spec.sample else [])
    shape = tuple(len(v) for v in sw.spec.grid.values()) + ((sw.spec.sample.n,) if sw.spec.sample else ())
    scen = [point_scenario(sw, p) for p in sw.points]
    coords = {}
    for d, name in enumerate(sw.grid_fields):
        first = [next(s for s, p in zip(scen, sw.points) if p["index"][d] == i) for i in range(shape[d])]
        coords[name] = (name, np.array([get_si(s, name) for s in first]), {"units": "SI (as the scenario field)"})
    if sw.spec.sample:
        coords["sample"] = ("sample", np.arange(sw.spec.sample.n))
        for name in sw.sample_fields:
            col = [get_si(s, name) for s, p in zip(scen, sw.points) if all(i == 0 for i in p["index"][:-1])]
            coords[name] = ("sample", np.array(col), {"long_name": "value drawn for this replicate (SI)"})
    names = sorted({k for r in results for k in r if k not in ("error", "lost")})
    ds = xr.Dataset(coords=coords, attrs={
        "title": "granwave parameter sweep",
        "base_scenario": json.dumps(sw.base_data),
        "measure": sw.spec.measure.model_dump_json(),
        "errors": json.dumps({", ".join(f"{k}={v}" for k, v in p["values"].items()): r["error"]
                              for p, r in zip(sw.points, results) if "error" in r}),
        "lost": json.dumps(lost)})
    for name in names:
        vals = [r.get(name) for r in results]
        if any(isinstance(v, list) for v in vals):         # peaks along a path: padded with NaN
            width = max(len(v) for v in vals if isinstance(v, list))
            arr = np.full(shape + (width,), np.nan)
            for p, v in zip(sw.points, vals):
                if isinstance(v, list):
                    arr[p["index"]][:len(v)] = v
            ds[name] = (dims + [f"{name}_contact"], arr, {"units": "N", "long_name": "peak normal force at "
                                                          "each contact along the path, from its first disk"})
        else:
            arr = np.full(shape, np.nan)
            for p, v in zip(sw.points, vals):
                arr[p["index"]] = np.nan if v is None else v
            unit = "N" if name.startswith("peak_") else "m/s" if "speed" in name else "1"
            ds[name] = (dims, arr, {"units": unit})
    ds["completed"] = (dims, np.reshape([not ({"error", "lost"} & set(r)) for r in results], shape),
                       {"long_name": "the point ran (false: its scenario was refused, or it was lost with its worker: "
                                     "attributes 'errors' and 'lost')"})
    ds["point_folder"] = (dims, np.reshape([f"points/{f.name}" for f in folders], shape))
    return ds
