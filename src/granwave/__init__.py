"""granwave: stress waves in granular, rock and porous media (after Sadd & Shukla, 1989)."""

__version__ = "0.1.0"
