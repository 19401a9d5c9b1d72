# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Simulation without ROS.

scripted obstacle motion, the execution of a joint trajectory on the free-floating robot (what
the obstacle_input and simulator nodes run) and the forecast of an execution's rest (what the
executive checks new obstacles against).

Layer: above robot, coupling, dynamics, cspace and scenario; below planning,
evaluation and report, which it does not import.
"""

from ffsr_core.simulation.execution import Execution, HANDOVER_TOLERANCE  # noqa: F401
from ffsr_core.simulation.monitoring import CHECK_STEP, Contact, Forecast  # noqa: F401
from ffsr_core.simulation.obstacle_motion import ObstacleMotion, ScriptedScene  # noqa: F401
