opo_add_module(robot
  SOURCES src/robot_model.cpp src/kinematics.cpp
  PUBLIC_DEPS opo::core)
target_compile_definitions(opo_robot PUBLIC
  OPO_ROBOT_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
