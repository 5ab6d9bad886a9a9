opo_add_module(core
  SOURCES
    src/status.cpp src/geometry.cpp src/camera.cpp src/plane.cpp src/ellipsoid.cpp
    src/box.cpp src/log.cpp src/io.cpp src/output_set.cpp src/stderr_capture.cpp src/yaml.cpp src/json.cpp
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE_DEPS spdlog::spdlog)
