cmake_minimum_required(VERSION 3.8)
project(bubbly_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BodyEvent.msg"
  "msg/Contour.msg"
  "msg/Contours.msg"
  "msg/SeparatorMetrics.msg"
  "msg/SolverStatus.msg"
  "msg/HeaterCommand.msg"
  "msg/HeaterZone.msg"
  "msg/InflowCommand.msg"
  "msg/InletFlow.msg"
  "msg/OutletCommand.msg"
  "msg/OutletFlow.msg"
  "msg/StepRequest.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
