"""Library figure functions return a Figure and leave matplotlib as they found it (backend, open figures)."""

import subprocess
import sys

import numpy as np

DRAW = """
import sys

import numpy as np
import matplotlib
matplotlib.use("svg")                       # a notebook's or a user's choice, not Agg
import numpy as np
from matplotlib.figure import Figure
from granwave.analysis import calibration, figures
from granwave.rock import brazil, gauges

grid = {(t1, t2): {"P2/P1": np.cos(np.radians(t2)), "duration_2": 60e-6 * (1 + t2 / 75)}
        for t1 in (0, 30) for t2 in (15, 45, 75)}
cal = calibration.Calibration(6.4e6, 32.0, 1000.0, 0.3, 1001.0, 0.31, np.zeros(2), 3,
                              [(6e6, 30.0, 990.0, 0.29), (6.4e6, 32.0, 1001.0, 0.31)])
rec = gauges.read_csv(brazil.shipped("marble_A_gauge_record.csv"))
made = [figures.branch_curves(grid), calibration.plot(cal, peaks=np.array([1.0, 0.8, 0.6])),
        *gauges.plot(rec, gauges.analyse(rec)).values()]
assert all(isinstance(f, Figure) for f in made), made
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
"""


def test_figure_functions_keep_the_backend_and_open_no_pyplot_figure():
    out = subprocess.run([sys.executable, "-c", DRAW], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "False"]


def test_the_report_saves_what_the_functions_return(tmp_path):
    from granwave.analysis import figures
    from granwave.io.figures import save

    fig = figures.branch_curves({(0, t2): {"P2/P1": 1.0 - t2 / 90, "duration_2": 6e-5} for t2 in (15, 45)})
    (path,) = save({"branch.png": fig}, tmp_path / "figs")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image as mpimg
    h, w = mpimg.imread(path).shape[:2]
    assert (w, h) == (9 * 110, round(3.6 * 110))          # the figure's own size and dpi


def _hcp_peaks():
    """An HCP block in its frame with peaks falling off from the charge, so the largest crowd around it."""
    from types import SimpleNamespace

    from granwave import assembly as asm
    from granwave.analysis import fabric
    from granwave.dem import Loading
    from granwave.dem.supports import frame_walls

    a = asm.hcp(10, 11)                     # the report's block, at the size reproduce draws it
    pairs = fabric.touching_pairs(a)
    charge = a.positions[a.index_of(a.tags["charge"])[0]]
    mid = a.positions[pairs].mean(axis=1)
    return SimpleNamespace(assembly=a, peak_pairs=a.ids[pairs], loading=Loading(walls=frame_walls(a)),
                           peak_normal=1000.0 * np.exp(-np.hypot(*(mid - charge).T) / 0.03))


def test_peak_map_labels_do_not_overlap_and_the_frame_and_a_scale_are_drawn():
    """Label boxes from the rendered Agg figure do not intersect, though the largest peaks crowd the charge."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from granwave.analysis import figures

    res = _hcp_peaks()
    fig = figures.peaks_on_assembly(res, 1000.0, label_above=0.0, max_labels=20)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    ax = fig.axes[0]
    boxes = [t.get_window_extent(renderer) for t in ax.texts]
    assert len(boxes) >= 8
    for i in range(len(boxes)):
        for j in range(i):
            assert not boxes[i].overlaps(boxes[j]), (ax.texts[i].get_text(), ax.texts[j].get_text())
    # every label is its bar's value, and the largest is there
    values = sorted(float(t.get_text()) for t in ax.texts)
    assert values[-1] == float(f"{res.peak_normal.max() / 1000.0:.2f}")
    # the frame: one segment per wall, at the wall's own end points
    frame = [c for c in ax.collections if isinstance(c, LineCollection) and c.get_label() == "frame"]
    assert len(frame) == 1
    np.testing.assert_allclose(frame[0].get_segments(), [[w.a, w.b] for w in res.loading.walls])
    # a scale bar one disk diameter long
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
    bars = [c for c in ax.artists if isinstance(c, AnchoredSizeBar)]
    assert len(bars) == 1 and bars[0].txt_label.get_text() == "25.4 mm"
