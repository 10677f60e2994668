"""A scenario of bodies in contact, read from a mapping (a TOML file's tables): bodies, charge, contact, frames,
probes, run.  Quantities are numbers in SI or strings with units (``granwave.units.to_si``).

    [[bodies]]   name, shape ("disk" | "half-plane" | "block"), material, thickness, size, fine;
                 disk: centre [x, y], radius, hole_radius (a borehole for a centre charge);
                 half-plane / block: corner [x, y] (lower left), width, height (the half-plane: a block whose
                 sides and bottom carry dashpots); its top edge is the free surface
    [charge]     body, kind ("borehole" | "patch"), pulse ("half-sine" | "sin2" | "triangular"), duration;
                 borehole: pressure; patch: at [x, y], width, force
    [[contact]]  slave, master, friction (0), reach
    [frames]     start, rate (frames/s), count, px_per_m; at (more frame times, e.g. a photograph's)
    [[probes]]   at [x, y]
    [run]        t_end, mirror (true: the half x >= 0, a mirror plane on x = 0), min_elements_per_wavelength (8)

Mirror runs keep every body's x >= 0 half and the charge's half (a patch's force is halved).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave import materials
from granwave.elastodynamics import bodies, boundaries, contact, integrate, loads, model, probes
from granwave.units import to_si

MIN_ELEMENTS_PER_WAVELENGTH = 8


@dataclass
class Scenario:
    model: model.Model
    supports: boundaries.Supports
    loads: list
    pairs: list
    t_end: float
    frame_times: np.ndarray
    px_per_m: float
    probes: np.ndarray
    mirror: bool
    notes: list = field(default_factory=list)


def _get(table: dict, key: str, where: str, dim: str | None = None, default=None):
    if key not in table:
        if default is None:
            raise ValueError(f"{where}.{key}: missing; give it" + (f" (in {dim})" if dim else ""))
        return default
    v = table[key]
    return to_si(v, dim, f"{where}.{key}") if dim is not None else v


def _positive(table, key, where, dim="m", default=None):
    v = _get(table, key, where, dim, default)
    if not v > 0:
        raise ValueError(f"{where}.{key} = {table.get(key)!r}: give a positive size in {dim}")
    return v


def _point(table, key, where):
    v = _get(table, key, where)
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"{where}.{key} = {v!r}: give [x, y], e.g. ['0 mm', '76.2 mm']")
    return np.array([to_si(c, "m", f"{where}.{key}") for c in v])


def _material(table, where):
    name = _get(table, "material", where, default="homalite100")
    try:
        return materials.get(str(name))
    except ValueError as e:
        raise ValueError(f"{where}.material: {e}") from None


def _bodies(spec: list, mirror: bool) -> tuple[list, list]:
    out, absorbing = [], []
    if not spec:
        raise ValueError("bodies: give at least one [[bodies]] table")
    for i, b in enumerate(spec):
        where = f"bodies[{i}]"
        name = str(_get(b, "name", where))
        shape = _get(b, "shape", where)
        mat = _material(b, where)
        h = _positive(b, "thickness", where)
        size = _positive(b, "size", where)
        fine = _positive(b, "fine", where, default=size)
        if shape == "disk":
            c = _point(b, "centre", where)
            r = _positive(b, "radius", where)
            hole = _get(b, "hole_radius", where, "m", 0.0)
            if not 0 <= hole < r:
                raise ValueError(f"{where}.hole_radius = {b.get('hole_radius')!r}: give 0 <= hole_radius < radius")
            if mirror and abs(c[0]) > 1e-12:
                raise ValueError(f"{where}.centre: a mirror run needs every disk centred on x = 0")
            out.append(dict(kind="disk", name=name, centre=c, radius=r, hole=hole, material=mat, h=h, size=size,
                            fine=fine))
        elif shape in ("half-plane", "block"):
            c = _point(b, "corner", where)
            w, ht = _positive(b, "width", where), _positive(b, "height", where)
            if mirror:
                if not c[0] < 0 < c[0] + w:
                    raise ValueError(f"{where}.corner: a mirror run needs the block to straddle x = 0")
                w, c = c[0] + w, np.array([0.0, c[1]])
            out.append(dict(kind="block", name=name, corner=c, width=w, height=ht, material=mat, h=h, size=size,
                            fine=fine))
            if shape == "half-plane":
                absorbing.append(name)
        else:
            raise ValueError(f"{where}.shape = {shape!r}: use 'disk', 'half-plane' or 'block'")
    names = [b["name"] for b in out]
    if len(set(names)) != len(names):
        raise ValueError(f"bodies: the names {names} repeat; give each body its own name")
    _no_overlap(out)
    return out, absorbing


def _no_overlap(specs: list) -> None:
    """Bodies may touch, not overlap (tolerance: 1e-9 of the sizes)."""
    for i, a in enumerate(specs):
        for j, b in enumerate(specs[:i]):
            pair = f"bodies[{j}] ({b['name']}) and bodies[{i}] ({a['name']})"
            if a["kind"] == b["kind"] == "disk":
                gap = np.hypot(*(a["centre"] - b["centre"])) - a["radius"] - b["radius"]
            elif a["kind"] == b["kind"] == "block":
                ox = min(a["corner"][0] + a["width"], b["corner"][0] + b["width"]) - max(a["corner"][0], b["corner"][0])
                oy = min(a["corner"][1] + a["height"], b["corner"][1] + b["height"]) - max(a["corner"][1], b["corner"][1])
                gap = -min(ox, oy)
            else:
                d, k = (a, b) if a["kind"] == "disk" else (b, a)
                x0, y0 = k["corner"]
                near = np.clip(d["centre"], [x0, y0], [x0 + k["width"], y0 + k["height"]])
                gap = np.hypot(*(d["centre"] - near)) - d["radius"]
                if np.all(near == d["centre"]):
                    gap = -d["radius"]
            if gap < -1e-9 * max(a.get("radius", a.get("width", 1.0)), 1e-3):
                raise ValueError(f"bodies: {pair} overlap by {-gap * 1e3:.4g} mm; move them apart so they only touch")


def _touch_points(specs: list, s: dict) -> list:
    """Where the other bodies touch body ``s``: polar angles (disk) or x positions on the top edge (block)."""
    out = []
    for o in specs:
        if o is s:
            continue
        if s["kind"] == "disk":
            if o["kind"] == "disk":
                d = o["centre"] - s["centre"]
                if np.hypot(*d) <= s["radius"] + o["radius"] + 1e-9:
                    out.append(float(np.arctan2(d[1], d[0])))
            elif abs(s["centre"][1] - s["radius"] - (o["corner"][1] + o["height"])) < 1e-9:
                out.append(-np.pi / 2)
        elif o["kind"] == "disk" and abs(o["centre"][1] - o["radius"] - (s["corner"][1] + s["height"])) < 1e-9:
            out.append(float(o["centre"][0]))
    return out


def build(spec: dict) -> Scenario:
    """Mesh, assemble and load a scenario; every bad field is refused in one line naming it."""
    run = spec.get("run", {})
    mirror = bool(run.get("mirror", False))
    t_end = _positive(run, "t_end", "run", "s")
    specs, absorbing = _bodies(spec.get("bodies", []), mirror)
    charge = spec.get("charge")
    if not charge:
        raise ValueError("charge: give a [charge] table (body, kind, pulse, duration, ...)")
    cb = str(_get(charge, "body", "charge"))
    if cb not in [b["name"] for b in specs]:
        raise ValueError(f"charge.body = {cb!r}: not a body; bodies: {', '.join(b['name'] for b in specs)}")
    kind = _get(charge, "kind", "charge")
    pulse = loads.Pulse(str(_get(charge, "pulse", "charge", default="half-sine")),
                        _positive(charge, "duration", "charge", "s"))
    patch_at = _point(charge, "at", "charge") if kind == "patch" else None
    built = []
    for s in specs:
        touch = _touch_points(specs, s)
        if s["kind"] == "disk":
            angles = touch + ([float(np.arctan2(*(patch_at - s["centre"])[::-1]))]
                              if kind == "patch" and s["name"] == cb else [])
            built.append(bodies.disk(s["name"], s["centre"], s["radius"], s["material"], s["h"], s["size"],
                                     s["fine"], contacts=angles, hole_radius=s["hole"], mirror=mirror))
        else:
            marks = touch + ([float(patch_at[0])] if kind == "patch" and s["name"] == cb else [])
            marks = [x for x in marks if s["corner"][0] <= x <= s["corner"][0] + s["width"]]
            built.append(bodies.block(s["name"], s["corner"], s["width"], s["height"], s["material"], s["h"],
                                      s["size"], s["fine"], marks=marks))
    _resolution(specs, pulse, run)
    m = model.assemble(built)
    mir = [(b.name, "mirror" if b.shape == "disk" else "left") for b in built] if mirror else []
    dash = [(n, e) for n in absorbing for e in ("bottom", "right") + (() if mirror else ("left",))]
    sup = boundaries.supports(m, mirror=mir, dashpots=dash)
    if kind == "borehole":
        load = loads.borehole(m, cb, _positive(charge, "pressure", "charge", "Pa"), pulse)
    elif kind == "patch":
        force = _positive(charge, "force", "charge", "N") / (2 if mirror else 1)
        width = _positive(charge, "width", "charge")
        edge = "rim" if next(b for b in built if b.name == cb).shape == "disk" else "top"
        load = loads.edge_patch(m, cb, patch_at, width, force, pulse, edge=edge)
    else:
        raise ValueError(f"charge.kind = {kind!r}: use 'borehole' (a centre charge) or 'patch' (a top charge)")
    pairs = []
    for i, c in enumerate(spec.get("contact", [])):
        where = f"contact[{i}]"
        sl, ma = str(_get(c, "slave", where)), str(_get(c, "master", where))
        for role, n in (("slave", sl), ("master", ma)):
            if n not in [b.name for b in built]:
                raise ValueError(f"{where}.{role} = {n!r}: not a body")
        master = next(b for b in built if b.name == ma)
        pairs.append(contact.Pair(sl, ma, master_edge="rim" if master.shape == "disk" else "top",
                                  friction=_get(c, "friction", where, "", 0.0),
                                  reach=_get(c, "reach", where, "m", None) if "reach" in c else None))
    fr = spec.get("frames", {})
    frame_times = np.zeros(0)
    if fr:
        start = _get(fr, "start", "frames", "s", 0.0)
        rate = _positive(fr, "rate", "frames", "1/s")
        count = int(_get(fr, "count", "frames", "", 20))
        if count < 1:
            raise ValueError(f"frames.count = {fr.get('count')!r}: give at least 1 frame")
        raw = fr.get("at", [])
        at = [to_si(x, "s", "frames.at") for x in (raw if isinstance(raw, (list, tuple)) else [raw])]
        if any(not x >= 0 for x in at):
            raise ValueError(f"frames.at = {raw!r}: give frame times >= 0, e.g. ['113 us']")
        frame_times = np.union1d(start + np.arange(count) / rate, at)
        if frame_times[-1] > t_end * (1 + 1e-9):
            raise ValueError(f"frames: the last frame at {frame_times[-1] * 1e6:.4g} us is after run.t_end = "
                             f"{t_end * 1e6:.4g} us; run longer or take fewer frames")
    px = _positive(fr, "px_per_m", "frames", "1/m", 2000.0) if fr else 2000.0
    pts = np.array([_point(p, "at", f"probes[{i}]") for i, p in enumerate(spec.get("probes", []))]).reshape(-1, 2)
    if mirror:
        pts[:, 0] = np.abs(pts[:, 0])
    if pts.size:
        outside = ~probes.inside(m, pts)
        if outside.any():
            k = int(np.flatnonzero(outside)[0])
            raise ValueError(f"probes[{k}].at = {spec['probes'][k]['at']!r} lies outside every body; give a point "
                             "inside one")
    return Scenario(m, sup, [load], pairs, t_end, frame_times, px, pts, mirror)


def _resolution(specs: list, pulse: loads.Pulse, run: dict) -> None:
    """Refuse a mesh too coarse for the pulse: the shear wave's pulse length over the element size."""
    need = _get(run, "min_elements_per_wavelength", "run", "", MIN_ELEMENTS_PER_WAVELENGTH)
    for i, s in enumerate(specs):
        lam = pulse.wavelength(s["material"].plate_wave_speeds()[1])
        per = lam / s["size"]
        if per < need:
            raise ValueError(f"bodies[{i}].size = {s['size'] * 1e3:.4g} mm gives {per:.3g} elements per wavelength "
                             f"of the pulse's S wave ({lam * 1e3:.4g} mm); at least {need:g} are needed: give size "
                             f"<= {lam / need * 1e3:.3g} mm or a longer charge.duration")


def run(sc: Scenario, every: int = 2, progress=None) -> integrate.Run:
    """March the scenario to its t_end, keeping its frames and probe histories."""
    return integrate.march(sc.model, sc.supports, sc.loads, sc.t_end, sc.pairs, frame_times=sc.frame_times,
                           probe_points=sc.probes if sc.probes.size else None, every=every, progress=progress)
