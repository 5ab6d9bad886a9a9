opo_add_module(robot
  SOURCES src/robot_model.cpp src/kinematics.cpp
  PUBLIC_DEPS opo::core)
