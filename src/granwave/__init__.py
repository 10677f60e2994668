"""granwave: stress waves in granular, rock and porous media (after Sadd & Shukla, 1989)."""

import os

# OpenMP threads that spin between parallel regions stall every region for a scheduler slice when the
# cores are shared (80,000 disks on 2 busy cores: 79 ms a step spinning, 5 ms passive; dem/threads.py).
# Set before numba loads its OpenMP runtime; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
