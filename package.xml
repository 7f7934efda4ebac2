<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mns_ros</name>
  <version>0.1.0</version>
  <description>The robotic mirror-neuron-system model of K. Rebrova (2013) as a ROS 2 node graph: an iCub-like arm in MuJoCo learns power, side and precision grasps with CACLA; F5 and STSp merge SOMs encode motor and visual sequences as k-WTA codes; a BAL network (the PF pathway) evokes motor codes from seen grasps (mirror activity); an STSa map forms view-invariant codes.</description>
  <maintainer email="mns_ros@example.org">mns_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every package the code imports, by its rosdep key (rosdistro's rosdep/*.yaml):
       ROS packages by name, Python ones as python3-* (the -pip keys install from PyPI). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>rosidl_runtime_py</exec_depend>
  <exec_depend>mns_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- mcap-ros2-support (pip) brings mcap, which mns_ros/bags reads MCAP files with -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-ruamel.yaml</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
