"""rolldrake: rolling-based manipulation of several objects at once
(Harada, Kaneko, Tsuji), analysed and simulated with Drake."""

from .analysis import Report, analyze
from .grasp import Grasp, GraspError, load_grasp

__all__ = ["Grasp", "GraspError", "Report", "analyze", "load_grasp"]
