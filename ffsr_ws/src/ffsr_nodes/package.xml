<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ffsr_nodes</name>
  <version>0.1.0</version>
  <description>rclpy nodes of the ffsr suite, thin adapters over ffsr_core: obstacle input,
    map server (coupling / obstruction / hybrid joint-space maps), planner, free-floating
    simulator, bag recorder and analysis, and the demo runner.</description>
  <maintainer email="ffsr-dev@example.com">ffsr developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ffsr_core</exec_depend>
  <exec_depend>ffsr_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>service_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags (bag_io: rosbag2 bags written and read in pure Python) has the pip-backed
       rosdep key python3-rosbags-pip; the project venv and the Docker image pin it to
       the lock's version (requirements/ros-jazzy.txt). -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
