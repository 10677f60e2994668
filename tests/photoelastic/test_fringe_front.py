"""The fringe-front speed: the report's way of measuring wave speed from the camera's frames."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.analysis import fringes
from granwave.dem.simulation import SimulationResult
from granwave.photoelastic import camera

N_DISKS = 16
A = asm.chain(N_DISKS)
D = 2 * A.radii[0]
TOP = A.positions[0, 1] + A.radii[0]


def front_result(c: float, load: float = 1000.0) -> SimulationResult:
    """A chain whose contacts load as a plane front running down at speed ``c`` reaches them.

    Each contact's normal force ramps linearly to ``load`` over the transit time
    of one disk, from the instant the front reaches its contact point.
    """
    pairs = np.stack([A.ids[:-1], A.ids[1:]], axis=1)
    depth = TOP - 0.5 * (A.positions[:-1, 1] + A.positions[1:, 1])
    t = np.arange(0.0, (N_DISKS + 2) * D / c, 0.5e-6)
    fn = load * np.clip((t[:, None] - depth[None, :] / c) / (D / c), 0.0, 1.0)
    none = np.zeros(0)
    return SimulationResult(
        contact_pairs=pairs, contact_time=t, contact_normal=fn, contact_tangential=np.zeros_like(fn),
        peak_pairs=pairs, peak_normal=fn.max(axis=0), peak_time=depth / c + D / c,
        wall_peak_pairs=np.zeros((0, 2), int), wall_peak_normal=none, wall_peak_time=none,
        disk_ids=np.zeros(0, int), disk_time=none, disk_position=np.zeros((0, A.n, 2)),
        disk_velocity=np.zeros((0, A.n, 2)), disk_omega=np.zeros((0, A.n)), disk_rotation=np.zeros((0, A.n)),
        energy_time=none, energy={}, assembly=A, parameters={})


def frames_of(c: float, n: int = 11):
    # from the first disk until the front has sat in the last disk a while (the last frames saturate)
    res = front_result(c)
    return camera.frames(res, np.linspace(0.3 * D / c, (N_DISKS + 1.5) * D / c, n), px_per_m=4000.0)


@pytest.mark.parametrize("c", [800.0, 500.0])
def test_fringe_front_speed_recovers_the_speed_of_the_loading_front(c):
    fr = frames_of(c)
    fit = fringes.fringe_front_speed(fr)
    assert fit.speed == pytest.approx(c, rel=0.03)
    # the first frame (no contact loaded yet) and the saturated last ones are left out
    assert 6 <= fit.n <= len(fr) - 3
    # keeping the saturated frames would bend the line
    assert fringes.fringe_front_speed(fr, edge=0.0).speed < 0.96 * c
    # a stretch of the path only
    part = fringes.fringe_front_speed(fr, window=(3 * D, 12 * D))
    assert part.n < fit.n and part.speed == pytest.approx(c, rel=0.04)


def test_a_different_front_speed_is_measured_as_such():
    fast = fringes.fringe_front_speed(frames_of(800.0, n=9)).speed
    slow = fringes.fringe_front_speed(frames_of(500.0, n=9)).speed
    assert fast / slow == pytest.approx(800.0 / 500.0, rel=0.04)


def test_front_position_is_the_farthest_half_order_pixel_and_ignores_specks():
    c = 800.0
    t = 5.5 * D / c                                  # contacts 1..5 loaded, the 5th half-way up
    fr = camera.frames(front_result(c), [t], px_per_m=4000.0)[0]
    s = fringes.front_position(fr, origin=(0.0, TOP))
    assert 5 * D < s < 6 * D                          # in the disk below the newest contact
    lit_y = fr.extent[3] - (np.nonzero(fr.fringe_order >= 0.5)[0] + 0.5) / 4000.0
    assert s == pytest.approx(TOP - lit_y.min())
    # direction and origin: looking up from the bottom, the front is the top of the lit region
    bottom = TOP - N_DISKS * D
    up = fringes.front_position(fr, direction=(0.0, 2.0), origin=(0.0, bottom))
    assert up == pytest.approx(lit_y.max() - bottom)
    # a lone bright pixel (or two) far ahead does not move the front; a 3 x 3 patch does
    row = int((fr.extent[3] - (TOP - 12 * D)) * 4000.0)
    col = fr.fringe_order.shape[1] // 2
    noisy = camera.Frame(fr.time, fr.fringe_order.copy(), fr.extent)
    noisy.fringe_order[row, col] = noisy.fringe_order[row - 40, col + 1] = 5.0
    assert fringes.front_position(noisy, origin=(0.0, TOP)) == s
    noisy.fringe_order[row - 1:row + 2, col - 1:col + 2] = 5.0
    assert fringes.front_position(noisy, origin=(0.0, TOP)) == pytest.approx(12 * D, abs=3 / 4000.0)
    # before any load there is no front
    dark = camera.frames(front_result(c), [0.0], px_per_m=4000.0)[0]
    assert np.isnan(fringes.front_position(dark))


def test_band_follows_the_front_along_one_path():
    """A fringe far ahead but off the path moves the front only when the whole frame counts."""
    img = np.zeros((100, 100))
    img[18:23, 48:53] = 1.0                   # on the path (x = 50 px), 20 px down
    img[58:63, 5:10] = 1.0                    # off the path, 60 px down
    fr = camera.Frame(0.0, img, (0.0, 0.1, -0.1, 0.0))       # 1 mm pixels, top edge at y = 0
    origin = (0.0505, 0.0)
    assert fringes.front_position(fr, (0, -1), origin) == pytest.approx(0.0625, abs=1e-3)
    assert fringes.front_position(fr, (0, -1), origin, band=0.005) == pytest.approx(0.0225, abs=1e-3)
    assert np.isnan(fringes.front_position(fr, (1, 0), origin, band=0.002))     # nothing lit along +x


def test_frames_after_the_front_has_left_are_never_drawn():
    """The reading stops at the first saturated frame, so a lazy camera draws no frame past it."""
    c = 800.0
    res = front_result(c)
    times = np.linspace(0.3 * D / c, (N_DISKS + 6) * D / c, 15)
    drawn = []

    def lazily():
        for fr in camera.iter_frames(res, times, px_per_m=4000.0):
            drawn.append(fr.time)
            yield fr

    fit = fringes.fringe_front_speed(lazily())
    assert fit.speed == pytest.approx(c, rel=0.03)
    # the reading stopped before the last frames, and drew none past the one where it stopped
    assert fit.n + 1 <= len(drawn) < len(times) - 3
    # the same reading on frames drawn all at once
    assert fringes.fringe_front_speed(camera.frames(res, times, px_per_m=4000.0)).speed == fit.speed


def test_several_readings_of_one_set_draw_each_frame_once(monkeypatch):
    c = 800.0
    res = front_result(c)
    times = np.linspace(0.3 * D / c, (N_DISKS + 6) * D / c, 15)
    every = camera.frames(res, times, px_per_m=4000.0)
    draws = []
    render = camera.render_forces
    monkeypatch.setattr(camera, "render_forces", lambda *a, **k: draws.append(1) or render(*a, **k))
    shots = camera.Frames(res, times, px_per_m=4000.0)
    for order in (0.5, 0.2, 0.5):
        assert fringes.fringe_front_speed(shots, order=order).speed == fringes.fringe_front_speed(every,
                                                                                                order=order).speed
    assert 0 < len(draws) < len(times)
    assert len(draws) == len(shots._drawn)


def test_one_pass_at_several_orders_reads_each_order_as_alone():
    """The orders share the frames' geometry but not their fronts: each ends where its own front leaves."""
    c = 800.0
    res = front_result(c)
    times = np.linspace(0.3 * D / c, (N_DISKS + 6) * D / c, 15)
    every = camera.frames(res, times, px_per_m=4000.0)
    orders = (0.5, 5.0, 2.0)
    together = fringes.fringe_front_speeds(every, orders)
    alone = [fringes.fringe_front_speed(every, order=q) for q in orders]
    assert [f.speed for f in together] == [f.speed for f in alone]
    assert [f.n for f in together] == [f.n for f in alone]
    assert len({f.n for f in alone}) > 1            # the orders' fronts leave at different frames
