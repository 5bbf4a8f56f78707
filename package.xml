<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>auv_formation</name>
  <version>0.1.0</version>
  <description>
    Event-triggered fixed-time multi-AUV formation control (Chen, Wang and Wang 2025): a
    5-DOF AUV plant simulator, virtual leader, RSDASO observers and barrier-Lyapunov
    controllers with an event trigger, as ROS 2 nodes in lockstep on simulated time, with a
    rosbag2-layout MCAP recorder.
  </description>
  <!-- .example: no project mail address exists yet -->
  <maintainer email="maintainers@auv-formation.example">auv-formation maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every key below is one rosdep resolves (a ROS package of Jazzy, or an entry of
       rosdep's python.yaml). The Python distribution's own list is pyproject.toml. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- the launch file -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- numba >= 0.60 is needed; a distribution's python3-numba may be older: then
       pip install "numba>=0.60" -->
  <exec_depend>python3-numba</exec_depend>
  <!-- mcap (the MCAP writer, pip "mcap>=1.1") has no rosdep key; the pip key
       mcap-ros2-support depends on it and so brings it in -->
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-ruff-pip</test_depend>
  <test_depend>domain_coordinator</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <!-- no rosdep key: distributed (Dask; the Monte Carlo cluster test), pip install
       "distributed>=2024.1" -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
