<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rrr_redundancy</name>
  <version>0.1.0</version>
  <description>
    Planar kinematically redundant 3(P)RRR parallel robot: numerical core,
    redundancy strategies and ROS 2 node suite after Kotlarski et al., ICRA 2010.
  </description>
  <maintainer email="maintainers@example.com">rrr_redundancy maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- rclpy.experimental.EventsExecutor, which every node spins in: backported to Jazzy in
       rclpy 7.1.4 (ros/rosdistro#44956) -->
  <exec_depend version_gte="7.1.4">rclpy</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- recording and analysis: rosbags, mcap and mcap-ros2-support come from pip, pinned in
       scripts/setup-venv.sh (no rosdep key is relied on for them) -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
