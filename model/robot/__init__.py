"""Any parallel robot with Π-joints as data: the general description, its compilation to
arrays, generic kinematics (product of exponentials, Newton inverse kinematics), its postures
as structures for the engine, and the analyses."""

from .analysis import RobotFrequencyResult, RobotStiffnessResult, robot_frequencies, robot_stiffness
from .compiled import CompiledRobot, compile_robot
from .description import RobotDescription
from .dynamics import RobotDynamicsResult, robot_inverse_dynamics  # noqa: F401 (re-exported)
from .kinematics import inverse_kinematics

__all__ = ["RobotDescription", "CompiledRobot", "compile_robot", "inverse_kinematics", "robot_stiffness",
           "robot_frequencies", "RobotStiffnessResult", "RobotFrequencyResult"]
