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
  // A cloud over the size cap is refused with the cap named (a config lowers it to 1000 here).
  {
    const fs::path small_cap = fs::path(::testing::TempDir()) / "seg_cap.yaml";
    std::ofstream(small_cap) << "max_points: 1000\n";
    std::ostringstream oc, ec;
    EXPECT_EQ(apps::run_cli({"segment", "--cloud", std::string(OPO_DATASETS_DIR) + "/mosd/test1.pcd", "--config",
                             small_cap.string(), "--out", out.string()},
                            oc, ec),
              2);
    EXPECT_NE(ec.str().find("has 307200 points; opo segment takes at most 1000 (the segmentation config's max_points)"),
              std::string::npos)
        << ec.str();
    EXPECT_FALSE(fs::exists(out));
  }
  // A --png that cannot be written: no label PCD either, and no temporary file.
  std::ostringstream o3, e3;
  const fs::path cloud = fs::path(OPO_DATASETS_DIR) / "mosd" / "test1.pcd";
  ASSERT_TRUE(fs::exists(cloud)) << cloud;
  EXPECT_EQ(
      apps::run_cli({"segment", "--cloud", cloud.string(), "--out", out.string(), "--png", "/nonexistent/labels.png"},
                    o3, e3),
      2);  // a folder that does not exist: refused before any work
  EXPECT_NE(e3.str().find("--png '/nonexistent/labels.png': the folder '/nonexistent' does not exist"),
            std::string::npos)
      << e3.str();
  EXPECT_FALSE(fs::exists(out));
  for (const auto& f : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(f.path().filename().string().rfind("never.pcd", 0), std::string::npos) << f.path();
}

// Malformed PCD files: each rejected before anything is allocated, exit 2, the file (and line
// where there is one) and what is wrong named, nothing written.
struct BadPcd {
  std::string name, content, message;
};

class CliSegmentBadPcd : public ::testing::TestWithParam<BadPcd> {};

TEST_P(CliSegmentBadPcd, RejectedWithFileLineAndWhat) {
  const fs::path cloud = fs::path(::testing::TempDir()) / ("bad_" + GetParam().name + ".pcd");
  { std::ofstream(cloud, std::ios::binary) << GetParam().content; }
  const fs::path out = fs::path(::testing::TempDir()) / ("bad_" + GetParam().name + "_out.pcd");
  fs::remove(out);
  std::ostringstream o, e;
  EXPECT_EQ(apps::run_cli({"segment", "--cloud", cloud.string(), "--out", out.string()}, o, e), 2) << e.str();
  EXPECT_NE(e.str().find(cloud.string()), std::string::npos) << e.str();
  EXPECT_NE(e.str().find(GetParam().message), std::string::npos) << e.str();
  EXPECT_FALSE(fs::exists(out));
}

const std::string kHeader = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

std::string lying_compressed() {
  std::string s = kHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {16, 2000000000u};  // 16 bytes that unpack to 2 GB
  s.append(reinterpret_cast<const char*>(sizes), 8);
  s.append(16, '\0');
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    All, CliSegmentBadPcd,
    ::testing::Values(
        BadPcd{"lying_compressed", lying_compressed(), "unpacks to 2000000000 bytes, the header's points need 24"},
        // Sizes that agree with the header and the file, over 16 bytes that are no LZF stream of
        // the 24 claimed (a back reference before the start): refused before PCL unpacks it.
        BadPcd{"compressed_not_lzf",
               kHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n" +
                   std::string("\x10\x00\x00\x00\x18\x00\x00\x00", 8) + std::string(16, '\xff'),
               "the compressed block's 16 bytes are not an LZF stream of the 24 bytes its sizes claim"},
        BadPcd{"compressed_past_end",
               kHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n" +
                   std::string("\xff\xff\x00\x00\x18\x00\x00\x00", 8),
               "the compressed block claims 65535 bytes"},
        BadPcd{"truncated_binary", kHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n" + std::string(20, '\0'),
               "need 36 bytes of data, the file has 20"},
        BadPcd{"points_disagree", kHeader + "WIDTH 3\nHEIGHT 2\nPOINTS 5\nDATA ascii\n1 2 3\n",
               "and POINTS (5) disagree"},
        BadPcd{"huge_width", kHeader + "WIDTH 99999999999\nHEIGHT 1\nDATA ascii\n1 2 3\n",
               ":6 is not a readable PCD file: WIDTH must be one count up to 50000000"},
        BadPcd{"zero_points", kHeader + "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n", "are 0 or over"},
        BadPcd{"fields_sizes", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
               "3 FIELDS but 2 SIZE, 3 TYPE and 3 COUNT values"},
        BadPcd{"bad_size", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
               ":2 is not a readable PCD file: SIZE value '3'"},
        BadPcd{"bad_type", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
               ":3 is not a readable PCD file: TYPE value 'Q'"},
        BadPcd{"ascii_word", kHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 five 6\n",
               ":11 is not a readable PCD file: 'five' is not a number"},
        BadPcd{"ascii_short_row", kHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5\n",
               "2 values where each point has 3"},
        BadPcd{"ascii_missing_rows", kHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n",
               "the header says 3 points, the data has 1"},
        BadPcd{"unknown_line", kHeader + "COLOUR red\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
               ":6 is not a readable PCD file: unknown header line 'COLOUR'"},
        BadPcd{"bad_data", kHeader + "WIDTH 1\nPOINTS 1\nDATA zipped\n",
               "DATA must be ascii, binary or binary_compressed"}),
    [](const auto& p) { return p.param.name; });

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
