#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "opo/apps/cli.h"
#include "opo/perception/cloud.h"
#include "opo/perception/segmentation.h"
#include "support/record.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

TEST(CliSegment, SamePointsSameOrderPlusLabels) {
  const std::string in = std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd";
  const fs::path out = fs::path(::testing::TempDir()) / "seg_test1.pcd";
  fs::remove(out);
  std::ostringstream o, e;
  ASSERT_EQ(apps::run_cli({"segment", "--cloud", in, "--out", out.string()}, o, e), 0) << e.str();
  std::vector<std::uint32_t> truth, labels;
  auto a = load_pcd(in, &truth);
  auto b = load_pcd(out.string(), &labels);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  ASSERT_EQ(a->size(), b->size());
  EXPECT_EQ(b->width, 640);
  EXPECT_EQ(b->height, 480);
  for (std::size_t i = 0; i < a->size(); ++i) {
    if (a->valid(i)) {
      ASSERT_EQ(a->points[i], b->points[i]) << i;
    } else {
      ASSERT_FALSE(b->valid(i));
      ASSERT_EQ(labels[i], 0u);
    }
  }
  EXPECT_EQ(a->rgba, b->rgba);
  const std::uint32_t max_label = *std::max_element(labels.begin(), labels.end());
  EXPECT_GE(max_label, 3u);  // plane (1) and at least two objects
  EXPECT_NE(o.str().find("mean best-match IoU"), std::string::npos);
}

TEST(CliSegment, BadInputs) {
  std::ostringstream o, e;
  EXPECT_EQ(apps::run_cli({"segment", "--cloud", "/nonexistent.pcd", "--out", "/tmp/x.pcd"}, o, e), 2);
  EXPECT_NE(e.str().find("does not exist"), std::string::npos);
  const fs::path bad = fs::path(::testing::TempDir()) / "bad.pcd";
  { std::ofstream(bad) << "garbage\n"; }
  std::ostringstream o2, e2;
  const fs::path out = fs::path(::testing::TempDir()) / "never.pcd";
  fs::remove(out);
  EXPECT_EQ(apps::run_cli({"segment", "--cloud", bad.string(), "--out", out.string()}, o2, e2), 2);
  EXPECT_NE(e2.str().find("not a readable PCD"), std::string::npos) << e2.str();
  EXPECT_FALSE(fs::exists(out));
  // A --png that cannot be written: no label PCD either, and no temporary file.
  std::ostringstream o3, e3;
  const fs::path cloud = fs::path(OPO_DATASETS_DIR) / "mosd" / "test1.pcd";
  ASSERT_TRUE(fs::exists(cloud)) << cloud;
  EXPECT_EQ(apps::run_cli({"segment", "--cloud", cloud.string(), "--out", out.string(), "--png", "/nonexistent/labels.png"},
                          o3, e3),
            1);
  EXPECT_NE(e3.str().find("/nonexistent/labels.png"), std::string::npos) << e3.str();
  EXPECT_FALSE(fs::exists(out));
  for (const auto& f : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(f.path().filename().string().rfind("never.pcd", 0), std::string::npos) << f.path();
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

// The measure, end to end: `opo segment` on the five mOSD clouds, labels read back from
// the written PCDs, mean over all truth segments of the best-matching segment's point IoU.
TEST(CliSegment, MosdThroughTheCommandLine) {
  constexpr double kMinMeanIou = 0.85;
  double sum = 0.0;
  int segments = 0;
  for (const char* name : {"test1", "test12", "test33", "test44", "test56"}) {
    const std::string in = std::string(OPO_DATASETS_DIR) + "/mosd/" + name + ".pcd";
    const fs::path out = fs::path(::testing::TempDir()) / (std::string("cli_") + name + ".pcd");
    std::ostringstream o, e;
    ASSERT_EQ(apps::run_cli({"segment", "--cloud", in, "--out", out.string()}, o, e), 0) << e.str();
    std::vector<std::uint32_t> truth, labels;
    ASSERT_TRUE(load_pcd(in, &truth).is_ok());
    ASSERT_TRUE(load_pcd(out.string(), &labels).is_ok());
    std::vector<std::uint32_t> ids;
    for (auto t : truth)
      if (t >= 20 && std::find(ids.begin(), ids.end(), t) == ids.end()) ids.push_back(t);
    sum += mean_best_match_iou(truth, labels) * ids.size();
    segments += static_cast<int>(ids.size());
  }
  test::record("summary", "opo segment on mOSD: mean best-match IoU over %d truth segments %.3f\n", segments, sum / segments);
  EXPECT_GE(sum / segments, kMinMeanIou);
}

}  // namespace
}  // namespace opo
