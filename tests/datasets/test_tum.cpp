#include "opo/datasets/tum.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>

#include "opo/core/geometry.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

const std::string kCabinet = std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet";

// A copy of the cabinet index files (not the images) that a test can break.
fs::path copy_index(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  for (const char* f : {"rgb.txt", "depth.txt", "groundtruth.txt", "detections_2d.txt", "camera.yaml"})
    fs::copy_file(fs::path(kCabinet) / f, d / f);
  fs::create_directory_symlink(fs::path(kCabinet) / "rgb", d / "rgb");
  fs::create_directory_symlink(fs::path(kCabinet) / "depth", d / "depth");
  return d;
}

void replace_line(const fs::path& file, int line_no, const std::string& text) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) lines.push_back(l);
  lines.at(line_no - 1) = text;
  std::ofstream out(file);
  for (const auto& x : lines) out << x << "\n";
}

TEST(Tum, OpensTheRealCabinetKeyframes) {
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok()) << ds.status().message();
  EXPECT_EQ(ds->frames.size(), 58u);
  EXPECT_EQ(ds->skipped_frames, 0);
  EXPECT_TRUE(ds->has_groundtruth);
  EXPECT_DOUBLE_EQ(ds->intrinsics.fx, 535.4);
  for (const auto& f : ds->frames) EXPECT_TRUE(f.T_world_camera.has_value());
  EXPECT_FALSE(ds->frames[0].detections.empty());
  auto frame = load_tum_frame(*ds, 0);
  ASSERT_TRUE(frame.is_ok()) << frame.status().message();
  EXPECT_EQ(frame->depth.width, 640);
  int valid = 0;
  for (float z : frame->depth.depth_m) valid += z > 0.3f && z < 8.0f;
  EXPECT_GT(valid, 100000);
  const PointCloud cloud = depth_to_cloud(*frame, ds->intrinsics);
  EXPECT_TRUE(cloud.organized());
  EXPECT_EQ(cloud.rgba.size(), cloud.size());
}

TEST(Tum, MalformedLinesNameFileAndLine) {
  {
    const fs::path d = copy_index("tum_cols");
    replace_line(d / "depth.txt", 5, "1341841279.5107");
    auto r = open_tum_dataset(d.string());
    ASSERT_FALSE(r.is_ok());
    EXPECT_NE(r.status().message().find("depth.txt:5: expected 2 columns (timestamp filename), got 1"), std::string::npos)
        << r.status().message();
  }
  {
    const fs::path d = copy_index("tum_order");
    replace_line(d / "rgb.txt", 6, "1341841270.0 rgb/1341841280.1825.jpg");
    auto r = open_tum_dataset(d.string());
    ASSERT_FALSE(r.is_ok());
    EXPECT_NE(r.status().message().find("rgb.txt:6: timestamp 1341841270.0 is not after the previous one"), std::string::npos)
        << r.status().message();
  }
  {
    const fs::path d = copy_index("tum_gt");
    replace_line(d / "groundtruth.txt", 4, "1341841278.8427 -2.55 0.98 1.10 0 0 0 0");
    auto r = open_tum_dataset(d.string());
    ASSERT_FALSE(r.is_ok());
    EXPECT_NE(r.status().message().find("groundtruth.txt:4:"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("zero norm"), std::string::npos);
  }
}

TEST(Tum, MissingImageSkipsTheFrameAndCountsIt) {
  const fs::path d = copy_index("tum_missing");
  replace_line(d / "rgb.txt", 5, "1341841280.1825 rgb/does_not_exist.jpg");
  auto r = open_tum_dataset(d.string());
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->frames.size(), 57u);
  EXPECT_EQ(r->skipped_frames, 1);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("rgb.txt:5: missing image"), std::string::npos);
}

TEST(Tum, EmptyDatasetTruncatedPngWrongSize) {
  {
    const fs::path d = fs::path(::testing::TempDir()) / "tum_empty";
    fs::remove_all(d);
    fs::create_directories(d);
    std::ofstream(d / "rgb.txt") << "# nothing\n";
    std::ofstream(d / "depth.txt") << "# nothing\n";
    auto r = open_tum_dataset(d.string(), TumOptions{0.02, std::nullopt, std::nullopt, "tum3"});
    ASSERT_FALSE(r.is_ok());
    EXPECT_NE(r.status().message().find("has no usable frames"), std::string::npos);
  }
  const fs::path d = fs::path(::testing::TempDir()) / "tum_bad_images";
  fs::remove_all(d);
  fs::create_directories(d / "rgb");
  fs::create_directories(d / "depth");
  fs::copy_file(fs::path(kCabinet) / "camera.yaml", d / "camera.yaml");
  const std::string depth0 = fs::path(kCabinet) / "depth" / "1341841278.8427.png";
  const std::string rgb0 = fs::path(kCabinet) / "rgb" / "1341841278.8427.jpg";
  fs::copy_file(rgb0, d / "rgb" / "a.jpg");
  fs::copy_file(rgb0, d / "rgb" / "b.jpg");
  {  // truncated PNG
    std::ifstream in(depth0, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(d / "depth" / "a.png", std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  std::ofstream(d / "rgb.txt") << "1.0 rgb/a.jpg\n2.0 rgb/b.jpg\n";
  std::ofstream(d / "depth.txt") << "1.0 depth/a.png\n2.0 depth/b.png\n";
  // A valid 16-bit PNG of the wrong size: written with the dataset writer at 320x240.
  RgbdFrame small;
  small.depth.width = 320;
  small.depth.height = 240;
  small.depth.depth_m.assign(320 * 240, 1.0f);
  ASSERT_TRUE(write_tum_dataset((d / "tmp").string(), {small}, PinholeCamera{}, 5000).is_ok());
  fs::copy_file(d / "tmp" / "depth" / "0.000000.png", d / "depth" / "b.png");
  auto ds = open_tum_dataset(d.string());
  ASSERT_TRUE(ds.is_ok()) << ds.status().message();
  auto a = load_tum_frame(*ds, 0);
  ASSERT_FALSE(a.is_ok());
  EXPECT_NE(a.status().message().find("cannot be decoded"), std::string::npos) << a.status().message();
  auto b = load_tum_frame(*ds, 1);
  ASSERT_FALSE(b.is_ok());
  EXPECT_NE(b.status().message().find("is 320x240, expected 640x480"), std::string::npos) << b.status().message();
}

TEST(Tum, WriterRoundTrip) {
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok());
  std::vector<RgbdFrame> frames;
  for (std::size_t i = 0; i < 2; ++i) frames.push_back(load_tum_frame(*ds, i).value());
  frames[0].instance_mask.assign(640 * 480, 0);
  frames[0].instance_mask[1000] = 7;
  const fs::path out = fs::path(::testing::TempDir()) / "tum_written";
  fs::remove_all(out);
  ASSERT_TRUE(write_tum_dataset(out.string(), frames, ds->intrinsics, ds->depth_scale).is_ok());
  auto back = open_tum_dataset(out.string());
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  ASSERT_EQ(back->frames.size(), 2u);
  auto f0 = load_tum_frame(*back, 0);
  ASSERT_TRUE(f0.is_ok()) << f0.status().message();
  EXPECT_EQ(f0->depth.depth_m, frames[0].depth.depth_m);  // 16-bit PNG at the same scale: exact
  EXPECT_EQ(f0->color.rgb, frames[0].color.rgb);          // PNG colour: lossless
  ASSERT_EQ(f0->instance_mask.size(), 640u * 480u);
  EXPECT_EQ(f0->instance_mask[1000], 7);
  ASSERT_TRUE(f0->T_world_camera.has_value());
  EXPECT_LT((f0->T_world_camera->translation() - frames[0].T_world_camera->translation()).norm(), 1e-6);
}

TEST(Tum, OdometryRoundTripAndMalformedOdometryNamesItsLine) {
  // A robot's recording: odometry.txt next to the ground truth, each frame's odometry pose by
  // its timestamp; frames the writer got none for have none.
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok());
  EXPECT_FALSE(ds->has_odometry);
  const fs::path out = fs::path(::testing::TempDir()) / "tum_odometry";
  fs::remove_all(out);
  const Eigen::Isometry3d odom = make_pose(Eigen::Vector3d(0.5, -0.25, 1.1), Eigen::Matrix3d(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())));
  TumWriter w(out.string(), ds->intrinsics, ds->depth_scale);
  ASSERT_TRUE(w.add(load_tum_frame(*ds, 0).value(), odom).is_ok());
  ASSERT_TRUE(w.add(load_tum_frame(*ds, 1).value()).is_ok());
  ASSERT_TRUE(w.finish().is_ok());
  auto back = open_tum_dataset(out.string());
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_TRUE(back->has_odometry);
  ASSERT_EQ(back->frames.size(), 2u);
  ASSERT_TRUE(back->frames[0].odometry_T_world_camera.has_value());
  EXPECT_LT((back->frames[0].odometry_T_world_camera->translation() - odom.translation()).norm(), 1e-6);
  EXPECT_LT(rotation_angle_between(back->frames[0].odometry_T_world_camera->linear(), odom.linear()), 1e-6);
  EXPECT_FALSE(back->frames[1].odometry_T_world_camera.has_value());

  replace_line(out / "odometry.txt", 3, "1341841278.8427 0.5 -0.25 nan-ish 0 0 0 1");
  auto bad = open_tum_dataset(out.string());
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("odometry.txt:3: column 4"), std::string::npos) << bad.status().message();
}

TEST(Tum, InstanceLabelsRoundTripAndABadLabelLineNamesItself) {
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok());
  RgbdFrame f = load_tum_frame(*ds, 0).value();
  f.instance_mask.assign(640 * 480, 0);
  f.instance_mask[1000] = 3;
  f.instance_labels = {"", "", "", "chair"};
  const fs::path out = fs::path(::testing::TempDir()) / "tum_labels";
  fs::remove_all(out);
  ASSERT_TRUE(write_tum_dataset(out.string(), {f}, ds->intrinsics, ds->depth_scale).is_ok());
  auto back = open_tum_dataset(out.string());
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  ASSERT_EQ(back->instance_labels.size(), 4u);
  EXPECT_EQ(back->instance_labels[3], "chair");
  auto f0 = load_tum_frame(*back, 0);
  ASSERT_TRUE(f0.is_ok());
  EXPECT_EQ(f0->instance_labels, f.instance_labels);
  std::ofstream(out / "masks" / "labels.txt") << "3 chair\n3 table\n";
  auto twice = open_tum_dataset(out.string());
  ASSERT_FALSE(twice.is_ok());
  EXPECT_NE(twice.status().message().find("labels.txt:2: instance id 3 given twice"), std::string::npos)
      << twice.status().message();
  std::ofstream(out / "masks" / "labels.txt") << "0 floor\n";
  auto zero = open_tum_dataset(out.string());
  ASSERT_FALSE(zero.is_ok());
  EXPECT_NE(zero.status().message().find("labels.txt:1: expected 'id label'"), std::string::npos) << zero.status().message();
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

// Copies the cabinet's first frames into another layout: file names per frame, and the depth
// re-encoded at that layout's scale (TUM's 5000 per metre to 7-Scenes' mm) when asked.
void copy_frames(const TumDataset& ds, std::size_t n, const std::function<std::pair<fs::path, fs::path>(std::size_t)>& names,
                 double depth_scale) {
  for (std::size_t i = 0; i < n; ++i) {
    const auto [rgb, depth] = names(i);
    fs::create_directories(rgb.parent_path());
    fs::create_directories(depth.parent_path());
    fs::copy_file(ds.frames[i].rgb_path, rgb, fs::copy_options::overwrite_existing);
    if (depth_scale == ds.depth_scale) {
      fs::copy_file(ds.frames[i].depth_path, depth, fs::copy_options::overwrite_existing);
    } else {
      // The depth at the new scale, through the writer of a one-frame TUM folder.
      RgbdFrame f = load_tum_frame(ds, i).value();
      const fs::path tmp = depth.parent_path() / "tmp_tum";
      ASSERT_TRUE(write_tum_dataset(tmp.string(), {f}, ds.intrinsics, depth_scale).is_ok());
      for (const auto& e : fs::directory_iterator(tmp / "depth")) fs::copy_file(e.path(), depth, fs::copy_options::overwrite_existing);
      fs::remove_all(tmp);
    }
  }
}

TEST(Tum, IclNuimAndSevenScenesLayoutsReadAsTheirOwn) {
  auto ds = open_tum_dataset(kCabinet);
  ASSERT_TRUE(ds.is_ok());
  const fs::path root = fs::path(::testing::TempDir()) / "layouts";
  fs::remove_all(root);
  // ICL-NUIM (TUM-compatible): associations.txt, a .gt.freiburg trajectory.
  const fs::path icl = root / "living_room_traj0_frei_png";
  copy_frames(*ds, 3, [&](std::size_t i) { return std::pair{icl / "rgb" / (std::to_string(i) + ".png"), icl / "depth" / (std::to_string(i) + ".png")}; },
              ds->depth_scale);
  {
    std::ofstream a(icl / "associations.txt"), g(icl / "livingRoom0.gt.freiburg");
    for (int i = 0; i < 3; ++i) {
      a << i << " depth/" << i << ".png " << i << " rgb/" << i << ".png\n";
      g << i << " " << 0.1 * i << " 0 1.5 0 0 0 1\n";
    }
  }
  ASSERT_EQ(detect_layout(icl.string()).value(), RecordingLayout::kIclNuim);
  auto a = open_dataset(icl.string());
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  ASSERT_EQ(a->frames.size(), 3u);
  EXPECT_DOUBLE_EQ(a->intrinsics.fx, 481.2);
  EXPECT_DOUBLE_EQ(a->depth_scale, 5000.0);
  ASSERT_TRUE(a->frames[2].T_world_camera.has_value());
  EXPECT_NEAR(a->frames[2].T_world_camera->translation().x(), 0.2, 1e-12);
  EXPECT_EQ(load_tum_frame(*a, 1).value().depth.depth_m, load_tum_frame(*ds, 1).value().depth.depth_m);
  // 7-Scenes: frame-NNNNNN.{color,depth,pose}, depth in mm; 3DMatch's camera-intrinsics.txt.
  const fs::path seven = root / "chess" / "seq-01";
  copy_frames(*ds, 2, [&](std::size_t i) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame-%06zu", i);
    return std::pair{seven / (std::string(stem) + ".color.png"), seven / (std::string(stem) + ".depth.png")};
  }, 1000.0);
  std::ofstream(seven / "frame-000000.pose.txt") << "1 0 0 0.5\n0 1 0 0\n0 0 1 1\n0 0 0 1\n";
  std::ofstream(seven / "frame-000001.pose.txt") << "0 -1 0 0.6\n1 0 0 0\n0 0 1 1\n0 0 0 1\n";
  ASSERT_EQ(detect_layout(seven.string()).value(), RecordingLayout::kSevenScenes);
  auto b = open_dataset(seven.string());
  ASSERT_TRUE(b.is_ok()) << b.status().message();
  ASSERT_EQ(b->frames.size(), 2u);
  EXPECT_DOUBLE_EQ(b->intrinsics.fx, 585.0);
  EXPECT_DOUBLE_EQ(b->depth_scale, 1000.0);
  EXPECT_NEAR(b->frames[1].timestamp_s, 1.0 / 30.0, 1e-12);
  EXPECT_NEAR(b->frames[1].T_world_camera->linear()(1, 0), 1.0, 1e-12);
  const auto d7 = load_tum_frame(*b, 0).value().depth.depth_m, dt = load_tum_frame(*ds, 0).value().depth.depth_m;
  ASSERT_EQ(d7.size(), dt.size());
  for (std::size_t k = 0; k < dt.size(); k += 97) EXPECT_NEAR(d7[k], dt[k], 0.0005 + 1e-6) << k;  // mm rounding
  std::ofstream(root / "chess" / "camera-intrinsics.txt") << "570 0 321\n0 571 241\n0 0 1\n";
  EXPECT_DOUBLE_EQ(open_dataset(seven.string()).value().intrinsics.fy, 571.0);
  std::ofstream(seven / "frame-000001.pose.txt") << "1 0 0\n0 1 0\n";
  auto bad = open_dataset(seven.string());
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("frame-000001.pose.txt: expected a 4 x 4 matrix, got 6 numbers"), std::string::npos)
      << bad.status().message();
}

}  // namespace
}  // namespace opo
