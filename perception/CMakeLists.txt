opo_add_module(perception
  SOURCES src/segmentation.cpp src/pcd_io.cpp src/rgbd.cpp src/normal_yaw.cpp src/floor.cpp
  PUBLIC_DEPS opo::core
  PRIVATE_DEPS pcl_common pcl_io)
target_include_directories(opo_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
