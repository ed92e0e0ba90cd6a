"""Plant models: DC gearmotors, quadrature encoders and DDR kinematics for n robots, stepped
by one compiled period (kernel.py)."""
from .encoder import EDGE_DTYPE, GRAY, ab_levels, counts, edges_between
from .motor import MotorModel
from .plant import Plant, Slip, wrap

__all__ = ["EDGE_DTYPE", "GRAY", "ab_levels", "counts", "edges_between", "wrap",
           "MotorModel", "Plant", "Slip"]
