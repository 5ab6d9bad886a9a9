// ROS 1 bags as recordings: a bag built from the bundled TUM cabinet frames maps to the same
// result as the same frames in a folder; bad bags and topics are refused with their names.
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/core/json.h"
#include "opo/datasets/rosbag.h"
#include "opo/datasets/tum.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

const std::string kCabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";
// The first keyframes only: without detections the objects come from geometric segmentation of
// every full-resolution frame, which is slow.
constexpr std::size_t kFrames = 10;

fs::path fresh(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  return d;
}

sensor_msgs::Image depth_msg(const RgbdFrame& f) {
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(f.timestamp_s);
  m.header.frame_id = "camera";
  m.width = f.depth.width;
  m.height = f.depth.height;
  m.encoding = "32FC1";
  m.step = 4 * m.width;
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  std::memcpy(m.data.data(), f.depth.depth_m.data(), m.data.size());
  return m;
}

sensor_msgs::Image color_msg(const RgbdFrame& f, double dt) {
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(f.timestamp_s + dt);
  m.width = f.color.width;
  m.height = f.color.height;
  m.encoding = "bgr8";
  m.step = 3 * m.width;
  m.data.resize(f.color.rgb.size());
  for (std::size_t i = 0; i + 2 < f.color.rgb.size(); i += 3) {
    m.data[i] = f.color.rgb[i + 2];
    m.data[i + 1] = f.color.rgb[i + 1];
    m.data[i + 2] = f.color.rgb[i];
  }
  return m;
}

// The cabinet's first frames as a bag (colour 5 ms after depth, TUM's topic names) and as a folder
// without ground truth or detections (a bag has neither).
struct Written {
  fs::path bag, folder;
};

const Written& cabinet_as_bag() {
  static const Written w = [] {
    Written out{fresh("cabinet.bag"), fresh("cabinet_folder")};
    auto ds = open_tum_dataset(kCabinet);
    EXPECT_TRUE(ds.is_ok());
    rosbag::Bag bag(out.bag.string(), rosbag::bagmode::Write);
    std::vector<RgbdFrame> frames;
    for (std::size_t i = 0; i < kFrames; ++i) {
      RgbdFrame f = load_tum_frame(*ds, i).value();
      f.T_world_camera.reset();
      f.detections.clear();
      sensor_msgs::CameraInfo ci;
      ci.header.stamp = ros::Time(f.timestamp_s);
      ci.width = ds->intrinsics.width;
      ci.height = ds->intrinsics.height;
      ci.K = {ds->intrinsics.fx, 0, ds->intrinsics.cx, 0, ds->intrinsics.fy, ds->intrinsics.cy, 0, 0, 1};
      bag.write("/camera/depth/image", ci.header.stamp, depth_msg(f));
      bag.write("/camera/rgb/image_color", ci.header.stamp, color_msg(f, 0.005));
      bag.write("/camera/rgb/camera_info", ci.header.stamp, ci);
      bag.write("/camera/depth/camera_info", ci.header.stamp, ci);
      frames.push_back(std::move(f));
    }
    bag.close();
    EXPECT_TRUE(write_tum_dataset(out.folder.string(), frames, ds->intrinsics, ds->depth_scale).is_ok());
    return out;
  }();
  return w;
}

TEST(Rosbag, ABagMapsToTheSameObjectsAsTheSameFramesInAFolder) {
  const Written& w = cabinet_as_bag();
  std::ostringstream o1, e1, o2, e2;
  const fs::path from_bag = fresh("map_from_bag"), from_folder = fresh("map_from_folder");
  ASSERT_EQ(apps::run_cli({"map", "--dataset", w.bag.string(), "--out", from_bag.string()}, o1, e1), 0) << e1.str();
  ASSERT_EQ(apps::run_cli({"map", "--dataset", w.folder.string(), "--out", from_folder.string()}, o2, e2), 0) << e2.str();
  auto a = json::load_file((from_bag / "objects.json").string());
  auto b = json::load_file((from_folder / "objects.json").string());
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  ASSERT_GE((*b)["objects"].size(), 1u);
  EXPECT_EQ((*a)["objects"], (*b)["objects"]);  // the same pixels, the same pipeline
  EXPECT_EQ((*a)["clusters"], (*b)["clusters"]);
  std::ifstream ta(from_bag / "trajectory.tum"), tb(from_folder / "trajectory.tum");
  std::string la, lb;
  int lines = 0;
  while (std::getline(tb, lb) && std::getline(ta, la)) {
    if (lb.rfind('#', 0) == 0) continue;
    EXPECT_EQ(la, lb);
    ++lines;
  }
  EXPECT_EQ(lines, static_cast<int>(kFrames));
}

TEST(Rosbag, TopicsAreChosenFromTheBagAndReported) {
  const Written& w = cabinet_as_bag();
  const fs::path out = fresh("bag_frames");
  auto sum = bag_to_tum(w.bag.string(), out.string(), BagOptions());
  ASSERT_TRUE(sum.is_ok()) << sum.status().message();
  EXPECT_EQ(sum->depth_topic, "/camera/depth/image");
  EXPECT_EQ(sum->color_topic, "/camera/rgb/image_color");
  EXPECT_EQ(sum->camera_info_topic, "/camera/rgb/camera_info");
  EXPECT_EQ(sum->frames, static_cast<int>(kFrames));
  EXPECT_EQ(sum->unpaired_depth, 0);
  auto ds = open_tum_dataset(out.string());
  ASSERT_TRUE(ds.is_ok()) << ds.status().message();
  EXPECT_DOUBLE_EQ(ds->intrinsics.fx, 535.4);
  // Colour 5 ms after depth: outside a 1 ms association window every depth image is unpaired.
  BagOptions tight;
  tight.max_time_difference_s = 0.001;
  auto none = bag_to_tum(w.bag.string(), fresh("bag_frames_tight").string(), tight);
  ASSERT_FALSE(none.is_ok());
  EXPECT_NE(none.status().message().find("has a colour image on /camera/rgb/image_color within"), std::string::npos)
      << none.status().message();
}

TEST(Rosbag, BadBagsAndTopicsNameThemselvesAndWriteNothing) {
  const Written& w = cabinet_as_bag();
  const fs::path junk = fresh("junk.bag");
  std::ofstream(junk) << "#ROSBAG V2.0\nnot really a bag";
  struct Case {
    std::vector<std::string> args;
    std::string names;
  };
  const std::vector<Case> cases = {
      {{"map", "--dataset", junk.string()}, "junk.bag"},
      {{"run", "--dataset", junk.string()}, "junk.bag"},
      {{"map", "--dataset", w.bag.string(), "--depth-topic", "/nope"}, "no depth topic /nope; its topics: "},
      {{"map", "--dataset", w.bag.string(), "--color-topic", "/camera/rgb/camera_info"},
       "colour topic /camera/rgb/camera_info holds sensor_msgs/CameraInfo, expected sensor_msgs/Image"},
      {{"map", "--dataset", kCabinet, "--depth-topic", "/camera/depth/image"}, "are for a ROS bag"},
  };
  for (const Case& c : cases) {
    const fs::path out = fresh("bad_bag_out");
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--out", out.string()});
    std::ostringstream o, e;
    EXPECT_EQ(apps::run_cli(args, o, e), 2) << c.names;
    EXPECT_NE(e.str().find(c.names), std::string::npos) << e.str();
    EXPECT_FALSE(fs::exists(out)) << c.names;
  }
  // No scratch folder is left behind.
  for (const auto& entry : fs::directory_iterator(fs::temp_directory_path()))
    EXPECT_EQ(entry.path().filename().string().rfind("opo_bag_", 0), std::string::npos) << entry.path();
}

}  // namespace
}  // namespace opo
