"""The analysis of Sections IV-VI: grasp files, constraint matrices, I_M, I_I,
I_IO and Conditions 1-3. numpy and Drake's MathematicalProgram only; it never
imports the simulation."""

from .grasp import Grasp, GraspError, grasp_from_dict, load_grasp
from .report import Report, analyze

__all__ = ["Grasp", "GraspError", "Report", "analyze", "grasp_from_dict", "load_grasp"]
