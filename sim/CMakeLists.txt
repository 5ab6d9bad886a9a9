# The simulator: scenes, rendering, the sensor model, execution, and the Robot it implements.
opo_add_module(sim
  SOURCES src/mesh.cpp src/renderer.cpp src/scene.cpp src/robot_body.cpp src/sensor.cpp src/executor.cpp
          src/scene_check.cpp src/scene_generator.cpp src/sim_robot.cpp src/closed_loop.cpp src/collider.cpp
  PUBLIC_DEPS opo::active
  PRIVATE_DEPS embree assimp::assimp)
