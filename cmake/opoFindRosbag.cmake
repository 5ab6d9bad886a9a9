# The imported target opo_rosbag: ROS 1 bag reading (librosbag-dev, libsensor-msgs-dev).
# rosbag_storage's catkin CMake config pulls in ament's Python tooling, so the headers and
# libraries are found directly. Used by opo's build (Dependencies.cmake) and by opoConfig.cmake.
if(TARGET opo_rosbag)
  return()
endif()
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_path(SENSOR_MSGS_INCLUDE_DIR sensor_msgs/Image.h REQUIRED)
set(_opo_rosbag_includes ${ROSBAG_INCLUDE_DIR} ${SENSOR_MSGS_INCLUDE_DIR})
foreach(_dir pluginlib class_loader rcutils rcpputils ament_index_cpp)  # rosbag/bag.h includes them
  find_path(_opo_inc_${_dir} NAMES ${_dir} PATHS /usr/include/${_dir} NO_DEFAULT_PATH)
  if(NOT _opo_inc_${_dir})
    message(FATAL_ERROR "rosbag: /usr/include/${_dir} not found (scripts/install_deps.sh installs librosbag-dev)")
  endif()
  list(APPEND _opo_rosbag_includes /usr/include/${_dir})
endforeach()
set(_opo_rosbag_libs)
foreach(_lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge)
  find_library(_opo_lib_${_lib} ${_lib} REQUIRED)
  list(APPEND _opo_rosbag_libs ${_opo_lib_${_lib}})
endforeach()
add_library(opo_rosbag INTERFACE IMPORTED)
set_target_properties(opo_rosbag PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_opo_rosbag_includes}"
                                            INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${_opo_rosbag_includes}"
                                            INTERFACE_LINK_LIBRARIES "${_opo_rosbag_libs}")
