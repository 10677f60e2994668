"""A synthetic high-speed camera: a DEM result seen through a circular polariscope.

Each frame shows the isochromatics the report's 20-frame Cranz-Schardin camera
would have recorded: for every disk, the whole-disk field of its instantaneous
contact forces -- with the other disks and with the walls, each at its contact
point on the rim -- and the charge on the loaded disk.  During a pulse those
forces do not balance -- the disks accelerate -- so each disk is drawn as the
elastostatic field of a disk accelerating under exactly the forces drawn: the
net force and moment of those forces give its d'Alembert body force
(``kernels`` docstring), and every drawn disk is balanced whatever the record
holds.  The wall forces are the engine's disk-wall histories
(``Simulation.record_contacts(walls=True)``); a result without them (an older
results.nc) draws its disks without their wall loads.  Gravity is a uniform body
force, so it needs no drawing of its own: a disk at rest on a floor is drawn
with its floor load and the body force that load implies, which is gravity's.
Static loads (``Loading.static``) are not drawn.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwave.results import SimulationResult
from granwave.photoelastic import disk as pdisk
from granwave.photoelastic import kernels, optics


@dataclass
class Frame:
    time: float
    fringe_order: np.ndarray          # (rows, cols), nan outside the disks
    extent: tuple[float, float, float, float]


def disk_forces_at(res: SimulationResult, t: float):
    """Per disk (in assembly order): boundary points and force vectors at time t (CSR arrays).

    The recorded sample nearest t: disk-disk contacts, disk-wall contacts (the force
    -(F_n n + F_t t) at centre + R n, ``SimulationResult``) and the pulses; a contact
    that carries no force, or a negative normal force (an increment below a
    prestress), is left out.
    """
    a = res.assembly
    n = a.n
    if res.disk_time.size and res.disk_ids.size == n:
        f = int(np.argmin(np.abs(res.disk_time - t)))
        order = a.index_of(res.disk_ids)
        centres = np.empty((n, 2))
        centres[order] = res.disk_position[f]
    else:
        centres = a.positions.copy()
    k = int(np.argmin(np.abs(res.contact_time - t)))
    r = a.radii
    owners, points, forces = [], [], []         # per contact's end, in the order a disk sums its loads
    if res.contact_pairs.size:
        fn, ft = res.contact_normal[k], res.contact_tangential[k]
        on = ~((fn < 0) | ((fn == 0) & (ft == 0)))     # never tension; a cohesive contact may shear at F_n = 0
        i = a.index_of(res.contact_pairs[on, 0])
        j = a.index_of(res.contact_pairs[on, 1])
        d = centres[j] - centres[i]
        nvec = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        tvec = np.stack([nvec[:, 1], -nvec[:, 0]], axis=1)
        on_j = fn[on, None] * nvec + ft[on, None] * tvec
        # disk i's end then disk j's, contact by contact
        owners.append(np.stack([i, j], axis=1).ravel())
        points.append(np.stack([centres[i] + r[i, None] * nvec, centres[j] - r[j, None] * nvec], axis=1).reshape(-1, 2))
        forces.append(np.stack([-on_j, on_j], axis=1).reshape(-1, 2))
    if res.wall_contact_pairs.size:
        fn, ft = res.wall_contact_normal[k], res.wall_contact_tangential[k]
        on = ~((fn < 0) | ((fn == 0) & (ft == 0)))
        i = a.index_of(res.wall_contact_pairs[on, 0])
        nvec = res.wall_contact_direction[k][on]
        tvec = np.stack([nvec[:, 1], -nvec[:, 0]], axis=1)
        owners.append(i)
        points.append(centres[i] + r[i, None] * nvec)
        forces.append(-(fn[on, None] * nvec + ft[on, None] * tvec))
    if res.loading is not None:
        for pulse in res.loading.pulses:
            amp = pulse.amplitude(res.contact_time[k])
            u = np.asarray(pulse.direction, float)
            i = a.index_of(pulse.disks)
            owners.append(i)
            points.append(centres[i] - r[i, None] * u)
            forces.append(np.broadcast_to(amp * u, (i.size, 2)))
    owner = np.concatenate(owners).astype(np.int64) if owners else np.zeros(0, np.int64)
    order = np.argsort(owner, kind="stable")
    fpos = np.concatenate(points).reshape(-1, 2)[order] if owners else np.zeros((0, 2))
    fvec = np.concatenate(forces).reshape(-1, 2)[order] if owners else np.zeros((0, 2))
    ptr = np.zeros(n + 1, np.int64)
    ptr[1:] = np.cumsum(np.bincount(owner, minlength=n))
    return centres, ptr, fpos, fvec


def render_forces(centres, radii, ptr, fpos, fvec, thickness: float, fringe_value: float, youngs: float,
                  poisson: float, px_per_m: float, margin: float = 0.0) -> Frame:
    """Fringe-order image of disks under the given boundary forces, each disk accelerating under its own net force
    and moment (disks drawn in parallel)."""
    lo = (centres - radii[:, None]).min(axis=0) - margin
    hi = (centres + radii[:, None]).max(axis=0) + margin
    cols = int(np.ceil((hi[0] - lo[0]) * px_per_m))
    rows = int(np.ceil((hi[1] - lo[1]) * px_per_m))
    if rows * cols > 50_000_000:
        raise ValueError(f"render: {rows} x {cols} pixels is too large; lower px_per_m")
    img = np.full((rows, cols), np.nan)
    owner = np.repeat(np.arange(centres.shape[0]), np.diff(ptr))
    breg = pdisk.hertz_widths(fvec, fpos, centres[owner], radii[owner], thickness, youngs, poisson)
    kernels.fringe_field(img, lo[0], hi[1], float(px_per_m), centres, radii, thickness, fringe_value, ptr, fpos, fvec, breg)
    return Frame(0.0, img, (lo[0], lo[0] + cols / px_per_m, hi[1] - rows / px_per_m, hi[1]))


def frames(res: SimulationResult, times, px_per_m: float = 4000.0) -> list[Frame]:
    """Fringe-order frames of a DEM result at the given times (the material of the first disk)."""
    return list(iter_frames(res, times, px_per_m))


def iter_frames(res: SimulationResult, times, px_per_m: float = 4000.0):
    """:func:`frames`, drawn one at a time as they are asked for (a reader that stops early draws no more)."""
    a = res.assembly
    m = a.materials[a.material[0]]
    if m.fringe_value is None:
        raise ValueError(f"camera: material {m.name!r} has no fringe value; it is not birefringent")
    for t in times:
        centres, ptr, fpos, fvec = disk_forces_at(res, t)
        fr = render_forces(centres, a.radii, ptr, fpos, fvec, float(a.thickness[0]), m.fringe_value,
                           m.youngs_modulus, m.poisson_ratio, px_per_m)
        fr.time = float(t)
        yield fr


class Frames:
    """The frames of :func:`iter_frames`, each drawn once, when a reader first asks for it, and kept: several
    readings of one set (e.g. fronts at several fringe orders) draw no frame twice, and none past the farthest
    any of them read."""

    def __init__(self, res: SimulationResult, times, px_per_m: float = 4000.0):
        self._source = iter_frames(res, times, px_per_m)
        self._drawn: list[Frame] = []

    def __iter__(self):
        k = 0
        while True:
            if k == len(self._drawn):
                fr = next(self._source, None)
                if fr is None:
                    return
                self._drawn.append(fr)
            yield self._drawn[k]
            k += 1


def cranz_schardin_times(res: SimulationResult, n: int = 20, start: float | None = None, stop: float | None = None):
    """``n`` equally spaced frame times over the run (the report's camera took 20)."""
    if int(n) < 1:
        raise ValueError(f"camera: {n} frames; take 1 or more")
    t = res.contact_time
    if t.size < 2:
        raise ValueError("camera: the run recorded no contact history; record contacts to render frames")
    return np.linspace(t[1] if start is None else start, t[-1] if stop is None else stop, int(n))


def to_rgb(frame: Frame, field: str = "dark", white: bool = False) -> np.ndarray:
    """Image (rows, cols, 3) in [0, 1]; the background is mid grey."""
    n = np.nan_to_num(frame.fringe_order, nan=0.0)
    if white:
        rgb = optics.white_light(n, field)
    else:
        rgb = np.repeat(optics.intensity(n, field)[..., None], 3, axis=2)
    rgb[np.isnan(frame.fringe_order)] = 0.5
    return rgb


def photograph(frame: Frame, field: str = "dark", noise: float = 0.0, blur_px: float = 0.0,
               illumination: float = 0.0, jpeg_quality: int | None = None, seed: int = 0) -> np.ndarray:
    """The frame as a colour camera would record it (uint8 RGB), for testing the photograph pipeline.

    Red: the disks under unpolarised light (bright disks on a dark ground), the
    channel the particles are found in; green: the fringes through the
    polariscope.  Then uneven lighting (brightness falling linearly by
    ``illumination`` across the image), Gaussian blur of ``blur_px``, noise of std
    ``noise`` (of full scale) and, if ``jpeg_quality`` is given, JPEG compression.
    """
    import io

    from PIL import Image
    from scipy.ndimage import gaussian_filter

    inside = np.isfinite(frame.fringe_order)
    fringes = optics.intensity(np.nan_to_num(frame.fringe_order), field)
    rgb = np.zeros(inside.shape + (3,))
    rgb[..., 0] = np.where(inside, 0.85, 0.1)
    rgb[..., 1] = np.where(inside, fringes, 0.0)
    cols = np.linspace(0.0, 1.0, inside.shape[1])
    rgb *= (1.0 - illumination * cols)[None, :, None]
    if blur_px > 0:
        rgb = gaussian_filter(rgb, sigma=(blur_px, blur_px, 0))
    if noise > 0:
        rgb = rgb + np.random.default_rng(seed).normal(0.0, noise, rgb.shape)
    out = np.round(np.clip(rgb, 0.0, 1.0) * 255).astype(np.uint8)
    if jpeg_quality is not None:
        buf = io.BytesIO()
        Image.fromarray(out).save(buf, format="JPEG", quality=int(jpeg_quality))
        out = np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))
    return out


def save_sequence(fr: list[Frame], folder: Path, field: str = "dark", white: bool = False) -> list[Path]:
    """PNG per frame and an animated GIF of the sequence (4 frames a second), each labelled with its time."""
    from PIL import Image, ImageDraw

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if not fr:
        raise ValueError("camera: no frames to save")
    paths, images = [], []
    for k, f in enumerate(fr):
        p = folder / f"frame_{k + 1:02d}.png"
        img = Image.fromarray(np.round(255 * to_rgb(f, field, white)).astype(np.uint8))
        ImageDraw.Draw(img).text((4, 2), f"frame {k + 1}, t = {f.time * 1e6:.1f} us", fill=(255, 255, 0))
        img.save(p)
        paths.append(p)
        images.append(img)
    gif = folder / "sequence.gif"
    images[0].save(gif, save_all=True, append_images=images[1:], duration=250, loop=0)
    return paths + [gif]
