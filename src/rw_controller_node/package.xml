<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rw_controller_node</name>
  <version>0.1.0</version>
  <description>Ride-by-wire roll controller: feedback linearisation of the reaction-wheel pendulum, moving roll reference, open-loop throw, actuator limits; with its ROS 2 node.</description>
  <maintainer email="maintainers@rw-stack.dev">rw-stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rw_interfaces</exec_depend>
  <exec_depend>rw_contract</exec_depend>
  <exec_depend>rw_common</exec_depend>
  <exec_depend>rw_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>   <!-- compiled_controller: the library in share/ -->
  <exec_depend>casadi-pip</exec_depend>   <!-- rw_controller_node.controller_codegen (make setup); not needed to run a built controller -->
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
