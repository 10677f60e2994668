"""The distinct element method for 2D disk assemblies (Papers B and C).

The names load lazily, so that ``granwave.dem.loads`` (pulses, walls: plain data) can be read
without compiling the engine.
"""

from importlib import import_module

_WHERE = {"ContactLaw": "contact", "PairOverride": "contact", "dynamic_stiffness": "contact",
          "hertz_collision_time": "contact", "Loading": "loads", "Pulse": "loads", "StaticLoad": "loads",
          "Wall": "loads", "Simulation": "simulation", "SimulationResult": "simulation",
          "UnstableTimeStep": "simulation", "set_threads": "simulation"}

__all__ = list(_WHERE)


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module 'granwave.dem' has no attribute {name!r}")
    return getattr(import_module(f"granwave.dem.{_WHERE[name]}"), name)
