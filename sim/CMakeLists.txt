opo_add_module(sim
  SOURCES src/mesh.cpp src/renderer.cpp src/scene.cpp
  PUBLIC_DEPS opo::planning
  PRIVATE_DEPS embree assimp::assimp)
