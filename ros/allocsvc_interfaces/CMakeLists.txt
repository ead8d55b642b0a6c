cmake_minimum_required(VERSION 3.8)
project(allocsvc_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LoadState.msg"
  "msg/Friction.msg"
  "msg/ArmLimits.msg"
  "msg/RobotModel.msg"
  "msg/Arm.msg"
  "msg/SolveOptions.msg"
  "msg/ArmWrench.msg"
  "msg/CrossCheck.msg"
  "msg/ArmSplit.msg"
  "msg/LoadTask.msg"
  "msg/WrenchCommands.msg"
  "srv/Solve.srv"
  "srv/Decompose.srv"
  DEPENDENCIES geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
