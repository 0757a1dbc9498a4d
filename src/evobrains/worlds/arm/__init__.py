"""The RV-M1-like robot arm of Zhang et al.'s active learning agents (sec. 2).

The public API; its module ``robot`` holds :class:`ArmParams`, :class:`Arm` (kinematics and
the network's codes; its docstring is the spec sheet) and :class:`Teacher`.
"""

from .robot import JOINTS, Angles, Arm, ArmParams, Codes, GridIndex, Positions, Teacher

__all__ = ["ArmParams", "Arm", "Teacher", "JOINTS", "GridIndex", "Positions", "Angles", "Codes"]
