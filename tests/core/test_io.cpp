#include "opo/core/io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "opo/core/json.h"

namespace opo {
namespace {

namespace fs = std::filesystem;

TEST(Io, ParseNumberListStrict) {
  auto ok = parse_number_list("1 -2.5 3e-1", "--x", 3);
  ASSERT_TRUE(ok.is_ok());
  EXPECT_DOUBLE_EQ((*ok)[2], 0.3);
  EXPECT_TRUE(parse_number_list("1, 2, 3", "--x", 3).is_ok());
  auto nan = parse_number_list("1 nan 3", "--joints", 3);
  ASSERT_FALSE(nan.is_ok());
  EXPECT_NE(nan.status().message().find("--joints: value 2 'nan' is not a finite number"),
            std::string::npos);
  EXPECT_FALSE(parse_number_list("1 abc", "--x").is_ok());
  EXPECT_FALSE(parse_number_list("1 2x", "--x").is_ok());
  auto count = parse_number_list("1 2", "--base", 3);
  ASSERT_FALSE(count.is_ok());
  EXPECT_NE(count.status().message().find("expected 3 numbers, got 2"), std::string::npos);
  EXPECT_FALSE(parse_number_list("inf 1 2", "--x", 3).is_ok());
}

TEST(Io, AtomicWriteLeavesNoTempFile) {
  const fs::path dir = fs::temp_directory_path() / "opo_test_io";
  fs::remove_all(dir);
  ASSERT_TRUE(ensure_output_directory(dir.string()).is_ok());
  const std::string path = (dir / "a.json").string();
  ASSERT_TRUE(write_file_atomic(path, "{}\n").is_ok());
  auto back = read_text_file(path);
  ASSERT_TRUE(back.is_ok());
  EXPECT_EQ(*back, "{}\n");
  int n = 0;
  for (const auto& f : fs::directory_iterator(dir)) n += f.is_regular_file();
  EXPECT_EQ(n, 1);
  // Missing folder: a clear error, nothing written.
  EXPECT_FALSE(write_file_atomic((dir / "missing" / "x").string(), "x").is_ok());
  EXPECT_EQ(read_text_file((dir / "nope").string()).status().code(), StatusCode::kNotFound);
  // A file where a folder is expected.
  EXPECT_FALSE(ensure_output_directory(path).is_ok());
  fs::remove_all(dir);
}

TEST(Json, ParseErrorNamesFileAndLine) {
  auto r = json::parse("{\n  \"a\": 1,\n  \"b\": ]\n}", "x.json");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("x.json:3:"), std::string::npos) << r.status().message();
  auto good = json::parse(R"({"v": [1, 2, 3], "s": 2.5})", "y.json");
  ASSERT_TRUE(good.is_ok());
  EXPECT_EQ(json::get_numbers(*good, "v", "y.json", 3)->size(), 3u);
  auto bad = json::get_numbers(*good, "v", "y.json", 4);
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("y.json.v: expected 4 numbers, got 3"), std::string::npos);
  EXPECT_FALSE(json::get_number(*good, "missing", "y.json").is_ok());
}

}  // namespace
}  // namespace opo
