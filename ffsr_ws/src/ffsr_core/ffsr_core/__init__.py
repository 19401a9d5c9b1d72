# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
ffsr_core: the science of the ffsr suite as a plain Python library (no ROS).

A planar free-floating space robot's coupling between arm and base (Generalized
Jacobian Matrix), its configuration-space maps (coupling, obstruction, hybrid) and
planners that keep the arm clear of obstacles while disturbing the base little.
See docs/design.md for the layout and docs/physics.md for the equations.
"""

# Each section re-exports the public API of one sub-package; keep to your section.
# (The sections go in module order, which ament_flake8's import-order check asks for.)

# --- coupling factors and map (coupling/)
# (factor and scalar names, defaults and the clip ceiling: ffsr_core.coupling)
from ffsr_core.coupling import (  # noqa: F401
    coupling_factor, coupling_map, singular_value_range, singular_values)

# --- configuration space (cspace/)
from ffsr_core.cspace import (  # noqa: F401
    base_poses, build_maps, clearance_map, CouplingNormalisation, CSpaceMaps, from_occupancy_grid,
    GridError, JointGrid, MapOptions, obstruction_map, OccupancyLayout, planar_slice, Polygon,
    PolygonError, robot_collides, slice_cut, to_occupancy_grid, validate_polygons)

# --- base motion (dynamics/)
from ffsr_core.dynamics import (  # noqa: F401
    attitude_change_along_path, BaseMotion, integrate_base_motion, segment_attitude_changes)
# --- disturbance summary (dynamics/disturbance.py)
from ffsr_core.dynamics import DisturbanceSummary  # noqa: F401

# --- evaluation (evaluation/)
from ffsr_core.evaluation import evaluate_path, PathMetrics, ScoreWeights  # noqa: F401

# --- planning (planning/)
from ffsr_core.planning import (  # noqa: F401
    ATTITUDE_TOLERANCE, DEFAULT_ACCELERATION_LIMIT, DEFAULT_GOAL_TOLERANCE, DEFAULT_SAMPLE_TIME,
    DEFAULT_SMOOTHING, DEFAULT_VELOCITY_LIMIT, FieldOptions, get_planner, GraphOptions,
    GraphPlanner, HybridFieldOptions, PathCost, plan, Planner, PLANNERS, PlanningError,
    PlanOptions, PlanRequest, PlanResult, PlanStatus, PotentialFieldPlanner, predict_disturbance,
    prepare_planners, register_planner, SAMPLING_PLANNERS, Termination, time_parameterize,
    time_polyline, Trajectory, WeightedGraphOptions)

# --- the planning problem (problem/)
from ffsr_core.problem import collides_in_motion, planning_problem, PlanningProblem  # noqa: F401

# --- robot model, loading and inverse kinematics (robot/)
from ffsr_core.robot import (  # noqa: F401
    Base, ik_branches, Kinematics, Link, list_presets, load_robot, robot_from_dict, robot_urdf,
    RobotConfigError, RobotModel)

# --- scenario (scenario.py)
from ffsr_core.scenario import load_scenario, Scenario, ScenarioError, Target  # noqa: F401

# --- simulation (simulation/)
from ffsr_core.simulation import (  # noqa: F401
    Contact, Execution, Forecast, HANDOVER_TOLERANCE, ObstacleMotion, ScriptedScene)
