# argonaut_msgs for a ROS 2 workspace: copy this folder into <ws>/src and `colcon build`.
# (argonaut's own build does not use this file: it generates the DDS types from ../dds/*.idl.)
cmake_minimum_required(VERSION 3.8)
project(argonaut_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The .msg files are the definitions; msg/*.idl hold the same types in IDL for tools that
# read IDL (listing "msg/Bearing.idl" here instead builds the same interface).
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Bearing.msg"
  "msg/HeardMessage.msg"
  "msg/Status.msg"
  "msg/EStop.msg"
  "msg/Say.msg"
  DEPENDENCIES std_msgs)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
