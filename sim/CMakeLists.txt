opo_add_module(sim
  SOURCES src/mesh.cpp src/renderer.cpp src/scene.cpp src/robot_body.cpp
  PUBLIC_DEPS opo::planning
  PRIVATE_DEPS embree assimp::assimp)
