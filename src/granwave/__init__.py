"""granwave: stress waves in granular, rock and porous media (after Sadd & Shukla, 1989)."""

import os

# OpenMP threads that spin between parallel regions stall every region for a scheduler slice when the
# cores are shared (80,000 disks on 2 busy cores: 79 ms a step spinning, 5 ms passive; dem/threads.py).
# A short spin (GOMP_SPINCOUNT iterations, some tens of microseconds) still keeps the threads awake
# between the few regions of one step: an idle thread's wake-up costs about 17 us a region, a spinning
# one's 6 us.  Set before numba loads its OpenMP runtime; a user's own settings win.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("GOMP_SPINCOUNT", "30000")

__version__ = "0.1.0"
