opo_add_module(sim
  SOURCES src/mesh.cpp src/renderer.cpp src/scene.cpp src/robot_body.cpp src/sensor.cpp src/executor.cpp
          src/closed_loop.cpp
  PUBLIC_DEPS opo::planning opo::mapping
  PRIVATE_DEPS embree assimp::assimp)
