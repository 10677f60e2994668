"""Library figure functions return a Figure and leave matplotlib as they found it (backend, open figures)."""

import subprocess
import sys

DRAW = """
import sys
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
