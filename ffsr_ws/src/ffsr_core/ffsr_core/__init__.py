"""ffsr_core: the science of the ffsr suite as a plain Python library (no ROS).

A planar free-floating space robot's coupling between arm and base (Generalized
Jacobian Matrix), its configuration-space maps (coupling, obstruction, hybrid) and
planners that keep the arm clear of obstacles while disturbing the base little.
See docs/design.md for the layout and docs/physics.md for the equations.
"""

# Each section re-exports the public API of one sub-package; keep to your section.

# --- robot model (robot/)
from ffsr_core.robot.model import Base, Kinematics, Link, RobotModel

# --- robot loading (robot/loader.py)

# --- coupling factors and map (coupling/)

# --- base motion (dynamics/)

# --- configuration space (cspace/) and scenario (scenario.py)

# --- planning (planning/) and evaluation (evaluation/)
