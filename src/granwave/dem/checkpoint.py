"""Checkpoints that cost the same at every step of a run: the state, and the records in append-only pieces.

``checkpoint.npz`` holds the engine's state (positions, springs, peaks, the
neighbour list, the clock: O(disks + contacts)) and, per recorder, how many
samples the pieces hold.  The samples themselves go to ``checkpoint.npz.parts/``,
one npz per checkpoint with only what was recorded since the one before, so a
checkpoint's cost does not grow with the run.  Every file is written under a
temporary name and renamed: a crash leaves the last whole checkpoint.  The
state is written after its piece, so a piece that no state names (a crash
between the two) is ignored, and overwritten by the next checkpoint.

Format 1 (one npz with the whole record, granwave before append-only pieces)
still loads.  Plain arrays only: no pickle.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from granwave.dem import loop as L
from granwave.dem.recorders import ContactRecorder, DiskRecorder, EnergyRecorder, WallContactRecorder
from granwave.errors import GranwaveError
from granwave.files import atomic_write

FORMAT = 2
READS = (1, 2)
_STATE = ("state", "theta", "ft_spring", "peak", "ft_wall", "wall_peak", "fext", "force", "wforce", "wtorque",
          "wall_force_disk", "wall_torque_disk")


def parts_folder(path) -> Path:
    path = Path(path)
    return path.with_name(path.name + ".parts")


def _write_npz(path: Path, data: dict) -> None:
    def write(tmp):
        with open(tmp, "wb") as fh:      # a handle: savez would add .npz to a name without it
            np.savez(fh, **data)
    atomic_write(path, write)


def save(sim, path, metadata: dict | None = None) -> None:
    """Append what each recorder took since the last checkpoint as a piece, then write the state."""
    path = Path(path)
    written, counts = sim._checkpoints
    piece = {}
    new_counts = {}
    for k, r in enumerate(sim.recorders):
        start = counts.get(k, 0)
        new_counts[k] = r.count
        for name, arr in r.piece(start).items():
            piece[f"r{k}_{name}"] = arr
    folder = parts_folder(path)
    folder.mkdir(exist_ok=True)
    part = written + 1
    _write_npz(folder / f"{part:06d}.npz", piece)
    data = {k: getattr(sim, k) for k in _STATE}
    data.update(sim.peak_rec.state())
    data.update(granwave_checkpoint=np.array(FORMAT), metadata=np.array(json.dumps(metadata or {})),
                scalars=sim._sc, integers=sim._ic, row_ptr=sim.row_ptr, ci=sim.ci, cj=sim.cj,
                wall_d=sim.wall_state[0], wall_w=sim.wall_state[1], parts=np.array(part),
                recorders=np.array(json.dumps([type(r).__name__ for r in sim.recorders])),
                counts=np.array([new_counts[k] for k in range(len(sim.recorders))], np.int64))
    for k, r in enumerate(sim.recorders):
        for name, arr in _binding(r).items():
            data[f"r{k}_bind_{name}"] = arr
    _write_npz(path, data)
    sim._checkpoints = (part, new_counts)
    for stale in folder.glob("*.npz"):          # pieces of an earlier, longer run into the same folder
        if stale.stem.isdigit() and int(stale.stem) > part:
            stale.unlink(missing_ok=True)


def _binding(r) -> dict:
    """What ties a recorder to the disks: its pairs (contacts) or disks, so a resume records the same ones."""
    if isinstance(r, ContactRecorder):
        return {"pairs": r.pairs, "i": r.i, "j": r.j}
    if isinstance(r, DiskRecorder):
        return {"idx": r.idx}
    return {}


def read(path) -> dict:
    """The arrays of a checkpoint's state file (npz, loaded without pickle), or a GranwaveError saying what the
    file is not."""
    data = None
    try:
        z = np.load(path, allow_pickle=False)
        if isinstance(z, np.lib.npyio.NpzFile):
            with z:
                data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise GranwaveError(f"checkpoint {path}: no such file", "checkpoint") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise GranwaveError(f"checkpoint {path}: not a granwave checkpoint (an npz file written by granwave run): "
                            f"{exc}; delete it and run again without --resume", "checkpoint") from None
    if data is None or "granwave_checkpoint" not in data:
        raise GranwaveError(f"checkpoint {path}: not a granwave checkpoint (no granwave_checkpoint entry); delete it "
                            "and run again without --resume", "checkpoint")
    if int(data["granwave_checkpoint"]) not in READS:
        raise GranwaveError(f"checkpoint {path}: format {int(data['granwave_checkpoint'])}, this granwave reads "
                            f"{', '.join(map(str, READS))}; run again without --resume", "checkpoint")
    data["metadata"] = json.loads(str(data["metadata"]))
    if "integers" in data:
        data["step_count"] = data["integers"][L.I_STEP]
    return data


def load(sim, path) -> dict:
    """Restore the state and records of a checkpoint into ``sim`` (built from the same scenario, with the same
    recorders attached); returns its metadata."""
    data = read(path)
    if data["state"].shape != sim.state.shape:
        raise GranwaveError(f"checkpoint {path}: it holds {data['state'].shape[0]} disks, the scenario "
                            f"{sim.pos.shape[0]}; resume with the scenario that wrote it", "checkpoint")
    if int(data["granwave_checkpoint"]) == 1:
        _load_format_1(sim, data)
        return data["metadata"]
    names = json.loads(str(data["recorders"]))
    if names != [type(r).__name__ for r in sim.recorders]:
        raise GranwaveError(f"checkpoint {path}: it was written with the recorders {names}, this run has "
                            f"{[type(r).__name__ for r in sim.recorders]}; resume with the scenario that wrote it",
                            "checkpoint")
    _restore_state(sim, data)
    sim._sc[:] = data["scalars"]
    sim._ic[:L.I_LAW] = data["integers"][:L.I_LAW]        # the law is the scenario's
    for k in ("force", "wforce", "wtorque", "wall_force_disk", "wall_torque_disk"):
        getattr(sim, k)[...] = data[k]
    folder = parts_folder(path)
    parts = int(data["parts"])
    pieces = []
    for part in range(1, parts + 1):
        f = folder / f"{part:06d}.npz"
        try:
            with np.load(f, allow_pickle=False) as z:
                pieces.append({k: z[k] for k in z.files})
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise GranwaveError(f"checkpoint {path}: its record piece {f} is missing or damaged ({exc}); run again "
                                "without --resume", "checkpoint") from None
    counts = {}
    for k, r in enumerate(sim.recorders):
        bind = {name.removeprefix(f"r{k}_bind_"): v for name, v in data.items() if name.startswith(f"r{k}_bind_")}
        for name, v in bind.items():
            setattr(r, name, v)
        prefix = f"r{k}_"
        r.restore([{name[len(prefix):]: v for name, v in p.items() if name.startswith(prefix)} for p in pieces])
        if r.count != int(data["counts"][k]):
            raise GranwaveError(f"checkpoint {path}: recorder {names[k]} holds {r.count} samples in its pieces, "
                                f"the state says {int(data['counts'][k])}; run again without --resume", "checkpoint")
        counts[k] = r.count
    contacts = sim.recorder(ContactRecorder)
    if contacts is not None:
        sim._contact_slots(contacts)
    sim._mid = False
    sim._checkpoints = (parts, counts)
    return data["metadata"]


def _restore_state(sim, data) -> None:
    """The neighbour lists, springs, peaks and loads of a checkpoint (both formats)."""
    sim.row_ptr, sim.ci, sim.cj = data["row_ptr"], data["ci"], data["cj"]
    sim.wall_state = (data["wall_d"], data["wall_w"])
    m = sim.ci.size
    sim.pair_keys = sim.ci.astype(np.int64) * sim.pos.shape[0] + sim.cj
    sim.stripe = int((sim.cj - sim.ci).max()) + 1 if m else max(1, sim.pos.shape[0])
    nwc = sim.wall_state[0].size
    sim.wforce, sim.wtorque = np.zeros((nwc, 2)), np.zeros(nwc)
    sim.state[:] = data["state"]      # in place: pos, vel and omega are views of it
    sim.theta, sim.ft_spring, sim.ft_wall = data["theta"], data["ft_spring"], data["ft_wall"]
    sim.fext, sim.wall_peak = data["fext"], data["wall_peak"]
    sim.peak = np.zeros((2, m)).T          # by column, as the kernel reads it
    sim.peak[:] = data["peak"]
    sim.force = np.zeros((sim.pos.shape[0], 4))
    sim.peak_rec.restore(data)


def _load_format_1(sim, data) -> None:
    """A checkpoint of format 1: the whole record in the state file, forces recomputed from the state."""
    _restore_state(sim, data)
    sc = sim._sc
    sc[:] = 0.0
    sc[L.S_TIME] = float(data["time"])
    sc[L.S_TRAVEL] = float(data["travel"]) if "travel" in data else 0.0
    sc[L.S_WORK] = float(data["work_loads"])
    sc[L.S_FIRST] = float(bool(data["first"]))
    sim._ic[L.I_STEP] = int(data["step_count"])
    sim._evaluate(0.0)            # forces at the restored state, without a tangential increment
    sim.ft_spring[:], sim.peak[:] = data["ft_spring"], data["peak"]
    sim.ft_wall[:], sim.wall_peak[:] = data["ft_wall"], data["wall_peak"]
    sc[L.S_LOCAL] = float(data["dissipated_local_damping"])
    sc[L.S_FRICTION] = float(data["dissipated_friction"])
    sc[L.S_GLOBAL] = float(data["dissipated_global_damping"])
    for r in sim.recorders:
        r.clear()
        if isinstance(r, ContactRecorder) and "contact_pairs" in data:
            r.pairs, r.i, r.j = data["contact_pairs"], data["contact_i"], data["contact_j"]
            r.restore([{"time": data["contact_time"], "normal": data["contact_normal"],
                        "tangential": data["contact_tangential"]}])
        elif isinstance(r, WallContactRecorder) and "wall_rec_counts" in data:
            r.restore([{"counts": data["wall_rec_counts"], "keys": data["wall_rec_keys"],
                        "normal": data["wall_rec_normal"], "tangential": data["wall_rec_tangential"],
                        "direction": data["wall_rec_direction"]}])
        elif isinstance(r, DiskRecorder) and "disk_idx" in data:
            r.idx = data["disk_idx"]
            r.restore([{"time": data["disk_time"], "pos": data["disk_pos"], "vel": data["disk_vel"],
                        "omega": data["disk_omega"], "theta": data["disk_theta"]}])
        elif isinstance(r, EnergyRecorder) and "energy_time" in data:
            cols = [data["energy_time"] if c == "time" else data[f"energy_{c}"] for c in L.ENERGY_COLUMNS]
            r.restore([{"energy": np.stack(cols, axis=1)}])
    contacts = sim.recorder(ContactRecorder)
    if contacts is not None:
        sim._contact_slots(contacts)
    sim._mid = False
    sim._checkpoints = (0, {})
