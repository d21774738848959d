"""pingrasp: human-like grasps by optimisation with postural synergies.

A hand (URDF + spec) is loaded with Pinocchio, its kinematics become CasADi
expressions, and IPOPT closes the gap between the contact links and an object
(paper: "Optimal Control of Grasping Problem Using Postural Synergies").
"""

from .exceptions import (
    ContactGeometryError,
    HandFileError,
    JointNotFound,
    LinkNotFound,
    PingraspError,
    ScenarioError,
    SpecError,
    SynergyError,
    UnsupportedJointError,
)
from .model.hand import Hand, HandSpec, load_hand
from .model.kinematics import SymbolicKinematics
from .model.objects import Cylinder, GraspObject, Sphere
from .nlp.problem import GraspProblem, ReachBounds, SolverOptions
from .result import GraspResult
from .study.scenario import Scenario
from .study.solver import Solver, solve
from .synergies import SynergyBasis, load_synergies, map_onto_hand

__version__ = "0.1.0"

__all__ = [
    "ContactGeometryError",
    "Cylinder",
    "GraspObject",
    "GraspProblem",
    "GraspResult",
    "Hand",
    "HandFileError",
    "HandSpec",
    "JointNotFound",
    "LinkNotFound",
    "PingraspError",
    "ReachBounds",
    "Scenario",
    "ScenarioError",
    "Solver",
    "SolverOptions",
    "SpecError",
    "Sphere",
    "SymbolicKinematics",
    "SynergyBasis",
    "SynergyError",
    "UnsupportedJointError",
    "load_hand",
    "load_synergies",
    "map_onto_hand",
    "solve",
]
