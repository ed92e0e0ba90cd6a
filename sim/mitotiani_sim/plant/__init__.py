"""Plant models: DC gearmotors, quadrature encoders and DDR kinematics, vectorised over robots."""
from .encoder import EDGE_DTYPE, GRAY, ab_levels, counts, edges_between
from .kinematics import arc_pose, integrate_arcs, wrap
from .motor import DriveTrain, MotorModel
from .plant import Plant, Slip

__all__ = ["EDGE_DTYPE", "GRAY", "ab_levels", "counts", "edges_between", "arc_pose",
           "integrate_arcs", "wrap", "DriveTrain", "MotorModel", "Plant", "Slip"]
