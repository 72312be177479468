<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swingfree_ros</name>
  <version>0.1.0</version>
  <description>
    Swing-free transport of suspended loads with a hydraulically actuated link:
    preshaped reference inputs (ramp on cycloid, impulse-sequence shapers) after
    Alici, Kapucu and Baysec (Mechatronics 10, 2000), a simulated servo-valve axis
    with a compound pendulum, a closed-loop position controller, rosbag2 recording
    and offline comparison.
  </description>
  <maintainer email="swingfree-ros@users.noreply.github.com">swingfree_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags (recorder_node, bag tools) has no rosdep key: pip install rosbags (docs/ros.md). -->
  <!-- mcap (MCAP writing with CRCs, integrity checks, repair) is installed with pip too:
       pip install mcap==1.6.0 zstandard==0.26.0 lz4==4.4.5 (requirements.txt, docs/ros.md). -->

  <!-- The ament lint test: test/test_flake8.py. ament_copyright is not declared: it has no
       wheel on PyPI, so the pip route (requirements-test.txt) could neither install it nor
       run its test; ament_pep257 is not declared: the docstrings follow the package's own
       convention (docs/ros.md, Tests). -->
  <test_depend>ament_flake8</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
