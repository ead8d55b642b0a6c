<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>allocsvc_interfaces</name>
  <version>0.1.0</version>
  <description>
    Messages and services of allocsvc: optimal force distribution among several arms that
    grasp one rigid payload (solve), the split of measured wrenches into co-active and
    counter-active parts (decompose), and a topic pair for control loops. allocsvc serves them
    through rmw_zenoh's conventions; this package only lets ROS 2 nodes speak them.
  </description>
  <maintainer email="allocsvc@example.org">allocsvc</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
