# Dataset readers/writers (code) next to the bundled data folders.
opo_add_module(datasets
  SOURCES src/tum.cpp src/rosbag.cpp
  PUBLIC_DEPS opo::perception
  PRIVATE_DEPS opencv_core opencv_imgcodecs opo_rosbag)
target_include_directories(opo_datasets SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
