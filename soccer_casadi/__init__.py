"""soccer-casadi: a kicked soccer ball in 3D as one symbolic CasADi hybrid model."""

from .batch import BatchResult, simulate_batch
from .components import Phase
from .config import load_scenario
from .hybrid import HybridModel
from .params import Air, Ball, Ground, Kick, ParameterError, Scenario, Settings
from .simulate import Simulator, simulate
from .trajectory import Event, Trajectory

__all__ = [
    "Air", "Ball", "BatchResult", "Event", "Ground", "HybridModel", "Kick", "ParameterError", "Phase",
    "Scenario", "Settings", "Simulator", "Trajectory", "load_scenario", "simulate", "simulate_batch",
]
__version__ = "0.1.0"
