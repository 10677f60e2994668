"""TOML scenario files, validated with pydantic; quantities with units read through pint.

See docs/scenario.md for the format.  Every mistake is reported as one
``ScenarioError`` naming the field and what to write instead.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

from granwave import assembly as asm
from granwave import materials as mat
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, StaticLoad, Wall
from granwave.dem.contact_models import model_class
from granwave.dem.deposition import random_packing
from granwave.dem.supports import frame_walls
from granwave.errors import GranwaveError
from granwave.files import read_toml
from granwave.units import to_si


MAX_STEPS = 1e9      # a run longer than this is a typo (seconds for microseconds), not a plan


class ScenarioError(ValueError):
    """A scenario file that cannot be run, with the field and the fix."""


def _q(dim):
    return BeforeValidator(lambda v: to_si(v, dim) if v is not None else None)


Length = Annotated[float, _q("m")]
Time = Annotated[float, _q("s")]
Force = Annotated[float, _q("N")]
Stiffness = Annotated[float, _q("N/m")]
Damping = Annotated[float, _q("N*s/m")]
Pressure = Annotated[float, _q("Pa")]
Density = Annotated[float, _q("kg/m**3")]
Accel = Annotated[float, _q("m/s**2")]
Speed = Annotated[float, _q("m/s")]
Size = Annotated[float, _q("m"), Field(gt=0, allow_inf_nan=False)]      # a disk's diameter or thickness


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class MaterialSpec(Strict):
    youngs_modulus: Pressure
    poisson_ratio: float
    density: Density
    fringe_value: Annotated[float, _q("N/m")] | None = None


class AssemblySpec(Strict):
    kind: Literal["chain", "square", "hcp", "hhcp", "geometry1b", "branch", "random", "csv"] = "hcp"
    rows: int = Field(8, ge=1)
    cols: int = Field(9, ge=1)
    n: int = Field(10, ge=2, description="disks in a chain or a random packing; cells of geometry 1b")
    theta1: float = Field(30.0, ge=0, le=90, description="branch angle of branch 1 (degrees)")
    theta2: float = Field(30.0, ge=0, le=90, description="branch angle of branch 2 (degrees)")
    polydispersity: float = Field(0.0, ge=0, lt=1)
    seed: int = 0
    diameter: Size = 25.4e-3
    thickness: Size = 6.35e-3
    material: str = "homalite100"
    file: str | None = None
    voids: list[int] = []
    inclusions: list[int] = []
    inclusion_material: str = "steel"

    @model_validator(mode="after")
    def _csv_needs_file(self):
        if self.kind == "csv" and not self.file:
            raise ValueError("assembly.kind = 'csv' needs assembly.file = 'disks.csv' (columns id,x_m,y_m,radius_m)")
        return self


class ContactSpec(Strict):
    kind: Literal["linear", "hertz"] = "linear"
    normal: str | None = None                      # sub-model names: granwave.dem.contact_models.REGISTRY
    damping: str = "velocity"
    tangential: str | None = None
    damping_coefficient: float | str | None = None     # in the damping model's unit (ContactLaw's doc)
    youngs_modulus: Pressure | None = None             # of normal = "hertz/material"
    poisson_ratio: float | None = None
    alpha: float = Field(0.27, ge=0)
    normal_stiffness: Stiffness | None = None
    tangential_stiffness_ratio: float = Field(1.0, ge=0)
    friction: float | None = Field(0.5, ge=0)
    cohesion: Force = 0.0
    normal_damping: Damping = 0.0
    tangential_damping: Damping = 0.0
    global_damping: Damping = 0.0


DiskRef = Union[int, str]


class LoadSpec(Strict):
    disks: list[DiskRef] = ["charge"]
    peak: Force = 1000.0
    duration: Time = 60e-6
    rise: Time | None = None
    start: Time = 0.0
    shape: Literal["triangular", "half-sine", "table"] = "triangular"
    direction: tuple[float, float] = (0.0, -1.0)
    table: str | None = None


class StaticLoadSpec(Strict):
    disks: list[DiskRef]
    force: tuple[Force, Force]


class WallSpec(Strict):
    a: tuple[Length, Length]
    b: tuple[Length, Length]
    material: str = "steel"


class SupportSpec(Strict):
    fixed: list[DiskRef] = []
    gravity: tuple[Accel, Accel] = (0.0, 0.0)
    frame: bool = Field(False, description="rigid walls on the sides and the bottom of the assembly")


class RunSpec(Strict):
    duration: Time = Field(300e-6, gt=0, description="the run ends exactly here")
    dt: Time | None = None
    threads: int | None = Field(None, ge=1)
    settle: bool = Field(False, description="reach static equilibrium under static loads first (prestress)")
    checkpoint_every: int = Field(0, ge=0, description="steps between checkpoints (0: a tenth of the run)")


class RecordSpec(Strict):
    contacts: Literal["all"] | list[tuple[int, int]] = "all"
    walls: bool | None = Field(None, description="record disk-wall contact histories (default: with contacts "
                                                  "= 'all' only)")
    contact_stride: int = Field(1, ge=1)
    disks: Literal["all", "none"] | list[int] = "all"
    disk_stride: int = Field(10, ge=1)
    energy_stride: int = Field(10, ge=1)


class Scenario(Strict):
    assembly: AssemblySpec = AssemblySpec()
    materials: dict[str, MaterialSpec] = {}
    contact: ContactSpec = ContactSpec()
    load: list[LoadSpec] = []
    static_load: list[StaticLoadSpec] = []
    wall: list[WallSpec] = []
    supports: SupportSpec = SupportSpec()
    run: RunSpec = RunSpec()
    record: RecordSpec = RecordSpec()


def _format(err: ValidationError) -> str:
    e = err.errors()[0]
    where = ".".join(str(p) for p in e["loc"]) or "scenario"
    msg = e["msg"].removeprefix("Value error, ")
    extra = ""
    if e["type"] == "extra_forbidden":
        msg = "is not a known field"
        extra = " (check the spelling; docs/scenario.md lists the fields)"
    return f"scenario field {where}: {msg}{extra}"


def load(path: str | Path) -> tuple[Scenario, Path]:
    return parse(read_toml(path, "scenario", ScenarioError)), Path(path).parent


def parse(data: dict) -> Scenario:
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format(exc)) from None


def _materials(sc: Scenario) -> dict[str, mat.Material]:
    known = dict(mat.LIBRARY)
    for name, m in sc.materials.items():
        try:
            known[name.lower()] = mat.Material(name.lower(), m.youngs_modulus, m.poisson_ratio, m.density,
                                               m.fringe_value, source="scenario file")
        except ValueError as exc:
            raise ScenarioError(f"scenario field materials.{name}: {exc}") from None
    return known


def build_assembly(sc: Scenario, base: Path = Path(".")) -> asm.Assembly:
    a = sc.assembly
    known = _materials(sc)
    if a.material.lower() not in known:
        raise ScenarioError(f"scenario field assembly.material: unknown material {a.material!r}; "
                            f"known: {', '.join(sorted(known))}")
    m = known[a.material.lower()]
    try:
        builders = {
            "chain": lambda: asm.chain(a.n, a.diameter, a.thickness, m),
            "square": lambda: asm.square(a.rows, a.cols, a.diameter, a.thickness, m),
            "hcp": lambda: asm.hcp(a.rows, a.cols, a.diameter, a.thickness, m),
            "hhcp": lambda: asm.hhcp(a.rows, a.cols, a.diameter, a.thickness, m),
            "geometry1b": lambda: asm.geometry_1b(a.n, a.diameter, a.thickness, m),
            "branch": lambda: asm.branch_chain(a.theta1, a.theta2, diameter=a.diameter, thickness=a.thickness,
                                               material=m),
            "random": lambda: random_packing(a.n, diameter=a.diameter, polydispersity=a.polydispersity,
                                             seed=a.seed, thickness=a.thickness, material=m),
            "csv": lambda: asm.Assembly.from_csv(base / a.file, a.thickness, known, a.material.lower()),
        }
        out = builders[a.kind]()
        if a.inclusions:
            if a.inclusion_material.lower() not in known:
                raise ValueError(f"inclusion_material: unknown material {a.inclusion_material!r}")
            out = asm.with_inclusions(out, a.inclusions, known[a.inclusion_material.lower()])
        if a.voids:
            out = asm.with_voids(out, a.voids)
        return out
    except ValueError as exc:
        raise ScenarioError(f"scenario field assembly: {exc}") from None


def disk_ids(refs, assembly: asm.Assembly, field: str) -> list[int]:
    out = []
    for r in refs:
        if isinstance(r, str):
            if r not in assembly.tags:
                raise ScenarioError(f"scenario field {field}: unknown tag {r!r}; give disk ids or one of "
                                    f"{sorted(assembly.tags) or 'no tags for this assembly'}")
            out.extend(assembly.tags[r])
        else:
            out.append(int(r))
    try:
        assembly.index_of(out)
    except ValueError as exc:
        raise ScenarioError(f"scenario field {field}: {exc}") from None
    return out


def build_simulation(sc: Scenario, base: Path = Path(".")) -> Simulation:
    assembly = build_assembly(sc, base)
    c = sc.contact
    try:
        coefficient = None if c.damping_coefficient is None else to_si(
            c.damping_coefficient, model_class("damping", c.damping).unit, field="contact.damping_coefficient")
        law = ContactLaw(kind=c.kind, alpha=c.alpha, normal_stiffness=c.normal_stiffness,
                         tangential_stiffness_ratio=c.tangential_stiffness_ratio, friction=c.friction,
                         cohesion=c.cohesion, normal_damping=c.normal_damping,
                         tangential_damping=c.tangential_damping, global_damping=c.global_damping,
                         normal=c.normal, damping=c.damping, tangential=c.tangential,
                         damping_coefficient=coefficient, youngs_modulus=c.youngs_modulus,
                         poisson_ratio=c.poisson_ratio)
    except ValueError as exc:
        raise ScenarioError(f"scenario field {exc}") from None
    pulses = []
    for k, ld in enumerate(sc.load):
        disks = disk_ids(ld.disks, assembly, f"load.{k}.disks")
        try:
            kw = dict(direction=ld.direction, start=ld.start, rise=ld.rise)
            if ld.shape == "table":
                if not ld.table:
                    raise ValueError("shape = 'table' needs table = 'pulse.csv' (columns time_s,force_N)")
                pulses.append(Pulse.from_csv(base / ld.table, disks, **kw))
            else:
                pulses.append(Pulse(disks, ld.peak, ld.duration, shape=ld.shape, **kw))
        except ValueError as exc:
            raise ScenarioError(f"scenario field load.{k}: {exc}") from None
    static = [StaticLoad(disk_ids(s.disks, assembly, f"static_load.{k}.disks"), s.force)
              for k, s in enumerate(sc.static_load)]
    try:
        walls = [Wall(w.a, w.b, w.material) for w in sc.wall]
    except ValueError as exc:
        raise ScenarioError(f"scenario field wall: {exc}") from None
    if sc.supports.frame:
        walls += frame_walls(assembly)
    for w in walls:
        if w.material not in _materials(sc):
            raise ScenarioError(f"scenario field wall.material: unknown material {w.material!r}")
    loading = Loading(pulses=pulses, static=static, walls=walls, gravity=sc.supports.gravity,
                      fixed=disk_ids(sc.supports.fixed, assembly, "supports.fixed"))
    _check_flight(sc, assembly, pulses, static)
    if sc.run.threads:
        from granwave.dem import set_threads
        try:
            set_threads(sc.run.threads)
        except ValueError as exc:
            raise ScenarioError(f"scenario field run.threads: {exc}") from None
    try:
        sim = Simulation(assembly, law, loading, dt=sc.run.dt)
        steps = np.ceil(sc.run.duration / sim.dt - 1e-9)
        if not steps >= 1:
            raise ValueError(f"run.duration = {sc.run.duration:.4g} s is shorter than one time step of {sim.dt:.3g} s: "
                             "give a longer run")
        if not steps <= MAX_STEPS:
            raise ValueError(f"run.duration = {sc.run.duration:.4g} s takes {steps:.3g} steps of {sim.dt:.3g} s, "
                             f"more than {MAX_STEPS:.0e}: shorten the run or soften the stiffest contact")
        # a whole number of steps ends at the duration: the step is the largest such one <= the stable dt
        sim.set_time_step(sc.run.duration / int(steps))
    except GranwaveError as exc:
        raise ScenarioError(f"scenario field {toml_name(exc.field or '')}: {toml_message(exc)}") from None
    except ValueError as exc:
        raise ScenarioError(f"scenario field {exc}") from None
    return sim


def _check_flight(sc: Scenario, assembly: asm.Assembly, pulses, static) -> None:
    """Refuse a load that would fling a disk beyond any packing (asm.MAX_COORDINATE) within the run, free of
    every contact: a pulse's impulse peak x duration over the disk's mass, times the run; a static force or
    gravity, a t^2 / 2.  Such a load is a typo, and the engine's neighbour grid would overflow."""
    m = assembly.masses()
    T = sc.run.duration
    reach = [(f"load.{k}.peak", p.max_force * p.duration / m[assembly.index_of(p.disks)].min() * T)
             for k, p in enumerate(pulses)]
    reach += [(f"static_load.{k}.force", np.hypot(*s.force) / m[assembly.index_of(s.disks)].min() * T * T / 2)
              for k, s in enumerate(static)]
    reach.append(("supports.gravity", np.hypot(*sc.supports.gravity) * T * T / 2))
    for field, x in reach:
        if not x <= asm.MAX_COORDINATE:
            raise ScenarioError(f"scenario field {field}: it would fling a disk {x:.3g} m within run.duration "
                                f"= {T:.4g} s, beyond any packing ({asm.MAX_COORDINATE:.0e} m); check its "
                                "exponent and unit")


def toml_name(field: str) -> str:
    """The scenario's name of an engine field: dt -> run.dt, pulses[0].peak -> load.0.peak, walls -> wall."""
    if field == "dt":
        return "run.dt"
    m = re.fullmatch(r"pulses\[(\d+)\](\.\w+)?", field)
    if m:
        return f"load.{m.group(1)}{m.group(2) or ''}"
    return {"walls": "wall", "pulses": "load"}.get(field, field)


def toml_message(exc: GranwaveError) -> str:
    """An engine refusal in the scenario's words."""
    return exc.renamed(toml_name)


def attach_recorders(sim: Simulation, sc: Scenario) -> None:
    r = sc.record
    try:
        walls = r.contacts == "all" if r.walls is None else r.walls
        sim.record_contacts(None if r.contacts == "all" else r.contacts, stride=r.contact_stride, walls=walls)
        if r.disks != "none":
            sim.record_disks(None if r.disks == "all" else r.disks, stride=r.disk_stride)
        sim.record_energy(stride=r.energy_stride)
    except ValueError as exc:
        raise ScenarioError(f"scenario field record: {exc}") from None


def record_bytes(sim: Simulation, steps: int) -> dict:
    """Expected bytes of results.nc and of the last checkpoint of a ``steps``-step run with ``sim``'s recorders:
    float64 samples of each recorded contact (normal, tangential), wall contact (normal, tangential,
    direction: the disks near a wall at the start) and disk (position, velocity, spin, rotation)."""
    from granwave.dem.recorders import ContactRecorder, DiskRecorder, WallContactRecorder

    parts, what = 0.0, []
    for r in sim.recorders:
        samples = steps // r.stride + 1
        if isinstance(r, ContactRecorder):
            n, per, name = r.pairs.shape[0], 2, "contacts"
        elif isinstance(r, WallContactRecorder):
            n, per, name = sim.wall_state[0].size, 4, "wall contacts"
        elif isinstance(r, DiskRecorder):
            n, per, name = r.idx.size, 6, "disks"
        else:
            continue
        parts += 8.0 * samples * n * per
        what.append(f"{n} {name} x {samples} samples")
    state = 8.0 * sim.state.size + 16.0 * sim.ci.size
    return {"results.nc": parts, "checkpoint.npz": parts + state, "what": ", ".join(what) or "nothing recorded"}


def n_steps(sim: Simulation, sc: Scenario) -> int:
    """Steps of the run: the time step divides the duration (see build_simulation)."""
    return int(round(sc.run.duration / sim.dt))


# fields that may change between a run and its --resume: they do not change the results
RESUMABLE = ("run.threads", "run.checkpoint_every")


def _flatten(value, prefix: str, out: dict) -> dict:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(value, list) and any(isinstance(v, dict) for v in value):
        for k, v in enumerate(value):
            _flatten(v, f"{prefix}.{k}", out)
    else:
        out[prefix] = json.dumps(value)
    return out


def fingerprint(sc: Scenario, base: Path = Path(".")) -> dict:
    """The scenario as field -> value (SI, JSON text), the files it reads by content, and one hash of it all.

    Stored in a checkpoint so that ``--resume`` refuses a scenario that changed; the
    fields in RESUMABLE are left out.
    """
    fields = {k: v for k, v in _flatten(sc.model_dump(mode="json"), "", {}).items() if k not in RESUMABLE}
    files = [("assembly.file", sc.assembly.file)] + [(f"load.{k}.table", ld.table) for k, ld in enumerate(sc.load)]
    for key, name in files:
        if name:
            try:
                fields[f"{key} (contents)"] = hashlib.sha256((base / name).read_bytes()).hexdigest()
            except OSError as exc:
                raise ScenarioError(f"scenario field {key}: {name!r} cannot be read: {exc.strerror}") from None
    digest = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()
    return {"scenario_sha256": digest, "fields": fields}


def differences(old: dict, new: dict) -> list[str]:
    """The fields in which two fingerprints differ, as 'field: old -> new'."""
    a, b = old.get("fields", {}), new.get("fields", {})
    return [f"{k}: {a.get(k, '(absent)')} -> {b.get(k, '(absent)')}" for k in sorted(set(a) | set(b))
            if a.get(k) != b.get(k)]
