<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rw_rider_node</name>
  <version>0.1.0</version>
  <description>Rider scenarios (ramp steer, step, sine sweep, lane change, constant-radius turn) and the ROS 2 node that publishes them.</description>
  <maintainer email="maintainers@rw-stack.dev">rw-stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rw_interfaces</exec_depend>
  <exec_depend>rw_contract</exec_depend>
  <exec_depend>rw_common</exec_depend>
  <exec_depend>rw_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>   <!-- Scenario.demand_rows (the studies), imported there only -->
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
