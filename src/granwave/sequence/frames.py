"""The frames of a high-speed sequence and their times: lab data, read without the engine."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwave.files import read_csv
from granwave.photoelastic import detect


@dataclass
class Sequence:
    """Frames of one assembly under one pulse: ``fringes`` and ``particles`` (frame, row, col) in [0, 1], the
    frame ``times`` (s, on the camera's clock) and the files they came from."""

    fringes: np.ndarray
    particles: np.ndarray
    times: np.ndarray
    paths: list

    @property
    def n(self) -> int:
        return int(self.times.size)

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.fringes.shape[1:])

    def subset(self, keep) -> "Sequence":
        """The frames ``keep`` (indices or a mask), in order."""
        k = np.arange(self.n)[keep]
        return Sequence(self.fringes[k], self.particles[k], self.times[k], [self.paths[i] for i in k])


def check_times(times, field: str = "times") -> np.ndarray:
    """Frame times as a float array, refused in one line unless finite and strictly increasing."""
    t = np.asarray(times, float).reshape(-1)
    if t.size == 0:
        raise ValueError(f"{field}: no frame times; give one time per frame")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{field}: frame {int(np.argmin(np.isfinite(t))) + 1} has no finite time; give every "
                         "frame's time in s")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"{field}: times are not increasing: frame {k + 2} at {t[k + 1]:.6g} s comes at or before "
                         f"frame {k + 1} at {t[k]:.6g} s; give the frames in the order they were taken")
    return t


def times_from_rate(n: int, rate: float, delay: float = 0.0) -> np.ndarray:
    """Times of ``n`` frames taken at ``rate`` frames a second, the first ``delay`` s after the pulse."""
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"--frame-rate {rate!r}: give the camera's frame rate > 0 (frames a second)")
    if not np.isfinite(delay):
        raise ValueError(f"--delay {delay!r}: give the first frame's delay after the pulse in s")
    return delay + np.arange(int(n)) / rate


def read_times(path: str | Path, n: int | None = None) -> np.ndarray:
    """Frame times from a CSV with a column ``time_s`` (and optionally ``frame``), one frame a row."""
    head, rows = read_csv(path, "times CSV", need=("time_s",), error=ValueError)
    col = head.index("time_s")
    out = []
    for line, cells in rows:
        try:
            out.append(float(cells[col]))
        except ValueError:
            raise ValueError(f"times CSV {str(path)!r}, line {line}: time_s {cells[col]!r} is not a number in s") \
                from None
    t = check_times(out, f"times CSV {str(path)!r}")
    if n is not None and t.size != n:
        raise ValueError(f"times CSV {str(path)!r}: {t.size} times for {n} frames; give one time per frame")
    return t


def read_frames(paths, times, fringe_channel: str = "green", particle_channel: str = "red") -> Sequence:
    """Read the frames (PNG, JPEG, TIFF or camera raw: ``detect.read_image``), each as its fringe and particle
    channels; refused in one line: frames of different sizes, a time count that does not match."""
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("frames: no frame files given")
    t = check_times(times)
    if t.size != len(paths):
        raise ValueError(f"times: {t.size} times for {len(paths)} frames; give one time per frame")
    fr, pa = [], []
    for k, p in enumerate(paths):
        img = detect.read_image(p, "raw")
        f = detect.channel(img, fringe_channel, "--fringe-channel")
        q = detect.channel(img, particle_channel, "--particle-channel")
        if fr and f.shape != fr[0].shape:
            raise ValueError(f"frames: {p.name} is {f.shape[1]} x {f.shape[0]} px but {paths[0].name} is "
                             f"{fr[0].shape[1]} x {fr[0].shape[0]}; every frame must have the same size (crop them "
                             "alike)")
        fr.append(f)
        pa.append(q)
    return Sequence(np.stack(fr), np.stack(pa), t, paths)


def from_arrays(fringes, particles, times) -> Sequence:
    """A sequence from images in memory (rendered frames, tests), checked as :func:`read_frames` checks files."""
    fr = [np.asarray(f, float) for f in fringes]
    pa = [np.asarray(p, float) for p in particles]
    t = check_times(times)
    if len(fr) != t.size or len(pa) != t.size:
        raise ValueError(f"times: {t.size} times for {len(fr)} frames; give one time per frame")
    for k, f in enumerate(fr):
        if f.shape != fr[0].shape or pa[k].shape != fr[0].shape:
            raise ValueError(f"frames: frame {k + 1} is {f.shape[1]} x {f.shape[0]} px but frame 1 is "
                             f"{fr[0].shape[1]} x {fr[0].shape[0]}; every frame must have the same size")
    return Sequence(np.stack(fr), np.stack(pa), t, [f"frame {k + 1}" for k in range(t.size)])
