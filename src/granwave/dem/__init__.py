"""The distinct element method for 2D disk assemblies (Papers B and C)."""

from granwave.dem.contact import ContactLaw, PairOverride, dynamic_stiffness, hertz_collision_time
from granwave.dem.loads import Loading, Pulse, StaticLoad, Wall
from granwave.dem.simulation import Simulation, SimulationResult, UnstableTimeStep, set_threads

__all__ = ["ContactLaw", "PairOverride", "dynamic_stiffness", "hertz_collision_time", "Loading", "Pulse",
           "StaticLoad", "Wall", "Simulation", "SimulationResult", "UnstableTimeStep", "set_threads"]
