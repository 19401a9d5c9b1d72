# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
cmake_minimum_required(VERSION 3.8)
project(ffsr_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Obstacle.msg"
  "msg/ObstacleArray.msg"
  "msg/PlanEndpoint.msg"
  "msg/PathMetrics.msg"
  "msg/MapInfo.msg"
  "msg/Plan.msg"
  "msg/BaseDisturbance.msg"
  "msg/CSpaceLayers.msg"
  "srv/PlanPath.srv"
  "srv/SetObstacles.srv"
  "action/ComputePlan.action"
  "action/ExecutePlan.action"
  "action/ReachGoal.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs trajectory_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)

if(BUILD_TESTING)
  find_package(ament_lint_auto REQUIRED)
  ament_lint_auto_find_test_dependencies()
endif()

ament_package()
