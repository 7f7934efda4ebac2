cmake_minimum_required(VERSION 3.16)
project(mns_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SparseCode.msg"
  "msg/Keypoints.msg"
  "msg/GraspEvent.msg"
  "msg/Recognition.msg"
  "msg/Development.msg"
  "srv/StepSim.srv"
  "srv/PlaceObject.srv"
  "srv/RequestGrasp.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

# ROS 2 from pip wheels (no ROS install; see README "How it is built"): the wheels'
# exported *__rosidl_generator_py targets carry the include paths of the machine that built
# them (/opt/python/...), which do not exist here, and cmake refuses such targets at
# generate time. Point them at this interpreter's headers instead. On a normal ROS 2
# install no target matches, so this block changes nothing there.
get_property(_mns_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
set(_mns_python_found FALSE)
foreach(_target IN LISTS _mns_targets)
  get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_includes AND "${_includes}" MATCHES "/opt/python/")
    if(NOT _mns_python_found)
      find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
      set(_mns_python_found TRUE)
    endif()
    set_target_properties(${_target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()
