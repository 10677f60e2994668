"""Transfer ratio against branch angle with its scatter, from `granwave sweep examples/branch_sweep.toml`.

    python examples/branch_sweep_figure.py branch-sweep/table.nc [figure.png]

Each marker is one replicate of the sample (its own friction, tangential stiffness and damping);
the line is the mean over replicates and over the other branch's angle, the bars one standard deviation.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

table = xr.load_dataset(sys.argv[1], engine="h5netcdf")
out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(sys.argv[1]).with_name("transfer_vs_angle.png")
fig, ax = plt.subplots(figsize=(6, 4))
for name, angle, colour in (("ratio_branch1", "assembly.theta1", "C0"), ("ratio_branch2", "assembly.theta2", "C1")):
    r = table[name]
    theta = table[angle].values
    others = [d for d in r.dims if d != angle]
    flat = r.transpose(angle, *others).values.reshape(theta.size, -1)
    jitter = np.linspace(-0.8, 0.8, flat.shape[1])
    for k, th in enumerate(theta):
        ax.plot(th + jitter, flat[k], ".", color=colour, alpha=0.5)
    ax.errorbar(theta, np.nanmean(flat, 1), np.nanstd(flat, 1), color=colour, capsize=3,
                label=f"branch {name[-1]} (P{3 if name[-1] == '1' else 2}/P1) vs its angle")
ax.set_xlabel("branch angle (degrees)")
ax.set_ylabel("transfer ratio: first branch contact / stem contact")
ax.set_title("Paper F branch-angle study (granwave sweep)")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"wrote {out}")
