#include "opo/core/io.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "opo/core/json.h"
#include "opo/core/output_set.h"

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

// Names in a folder (sorted), hidden ones included.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Io, ATextFileOverTheCapIsRefusedBeforeItIsRead) {
  const fs::path p = fs::temp_directory_path() / "opo_test_io_cap.yaml";
  ASSERT_TRUE(write_file_atomic(p.string(), std::string(3000000, '#')).is_ok());
  auto capped = read_text_file(p.string(), 1u << 20);
  ASSERT_FALSE(capped.is_ok());
  EXPECT_NE(capped.status().message().find("is 2 MiB; opo reads text files of at most 1 MiB"), std::string::npos)
      << capped.status().message();
  EXPECT_TRUE(read_text_file(p.string()).is_ok());  // under the default cap
  fs::remove(p);
}

TEST(OutputSet, ANewSetReplacesTheOldWholeAndLeavesNothingElse) {
  const fs::path root = fs::temp_directory_path() / "opo_test_output_set";
  fs::remove_all(root);
  const fs::path out = root / "runs" / "a";
  {
    auto set = OutputSet::begin(out.string());
    ASSERT_TRUE(set.is_ok()) << set.status().message();
    ASSERT_TRUE((*set)->write("old.txt", "1").is_ok());
    ASSERT_TRUE((*set)->write("sub/x.txt", "2").is_ok());
    EXPECT_FALSE(fs::exists(out));  // nothing visible before the commit
    ASSERT_TRUE((*set)->commit().is_ok());
  }
  EXPECT_EQ(listing(out), (std::vector<std::string>{".opo_output", "old.txt", "sub"}));
  {
    auto set = OutputSet::begin(out.string());
    ASSERT_TRUE(set.is_ok());
    ASSERT_TRUE((*set)->write("new.txt", "3").is_ok());
    EXPECT_EQ(listing(out), (std::vector<std::string>{".opo_output", "old.txt", "sub"}));  // the old set until the commit
    ASSERT_TRUE((*set)->commit().is_ok());
  }
  EXPECT_EQ(listing(out), (std::vector<std::string>{".opo_output", "new.txt"}));  // replaced whole, not merged
  EXPECT_EQ(listing(root / "runs"), (std::vector<std::string>{"a"}));  // no staging, no old set
  fs::remove_all(root);
}

TEST(OutputSet, AFailedRunLeavesThePreviousStateAsItWas) {
  const fs::path root = fs::temp_directory_path() / "opo_test_output_set_fail";
  fs::remove_all(root);
  const fs::path out = root / "deep" / "er" / "out";
  {
    auto set = OutputSet::begin(out.string());
    ASSERT_TRUE(set.is_ok());
    ASSERT_TRUE((*set)->write("half.txt", "x").is_ok());
  }  // no commit: the run failed
  EXPECT_FALSE(fs::exists(root / "deep"));  // the parents it created are gone too
  fs::create_directories(out);
  ASSERT_TRUE(write_file_atomic((out / "kept.txt").string(), "k").is_ok());
  ASSERT_TRUE(write_file_atomic((out / ".opo_output").string(), "").is_ok());
  {
    auto set = OutputSet::begin(out.string());
    ASSERT_TRUE(set.is_ok());
    ASSERT_TRUE((*set)->write("half.txt", "x").is_ok());
  }
  EXPECT_EQ(listing(out), (std::vector<std::string>{".opo_output", "kept.txt"}));
  EXPECT_EQ(listing(out.parent_path()), (std::vector<std::string>{"out"}));
  // A killed run's staging folder (a pid that no longer runs) is removed by the next run.
  const fs::path stale = out.parent_path() / ".out.staging.999999999";
  fs::create_directories(stale);
  {
    auto set = OutputSet::begin(out.string());
    ASSERT_TRUE(set.is_ok());
  }
  EXPECT_FALSE(fs::exists(stale));
  fs::remove_all(root);
}

// Waits up to `timeout_s` for `path` to disappear (the watchdog removes it asynchronously).
bool gone_within(const fs::path& path, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (fs::exists(path)) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

constexpr double kWatchdogTimeoutS = 10.0;  // generous: the watchdog is a shell started at begin()

TEST(OutputSet, AKilledRunsStagingAndTheFoldersItCreatedAreRemovedByItsWatchdog) {
  const fs::path root = fs::temp_directory_path() / ("opo_test_output_set_kill_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path out = root / "new" / "deeper" / "out";
  const pid_t child = ::fork();
  if (child == 0) {  // a run that dies by SIGKILL in its write phase: no destructor runs
    auto set = OutputSet::begin(out.string());
    if (!set.is_ok() || !(*set)->write("half.txt", std::string(1 << 16, 'x')).is_ok()) ::_exit(3);
    ::raise(SIGKILL);
    ::_exit(4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child did not get as far as its kill";
  EXPECT_TRUE(gone_within(root / "new", kWatchdogTimeoutS)) << "the killed run left its staging or its parents";
  EXPECT_TRUE(fs::is_empty(root));

  // Into a folder holding a previous set: the kill leaves exactly that set.
  fs::create_directories(out);
  ASSERT_TRUE(write_file_atomic((out / ".opo_output").string(), "").is_ok());
  ASSERT_TRUE(write_file_atomic((out / "kept.txt").string(), "k").is_ok());
  const pid_t second = ::fork();
  if (second == 0) {
    auto set = OutputSet::begin(out.string());
    if (!set.is_ok() || !(*set)->write("half.txt", "x").is_ok()) ::_exit(3);
    ::raise(SIGKILL);
    ::_exit(4);
  }
  ASSERT_EQ(::waitpid(second, &status, 0), second);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(gone_within(out.parent_path() / (".out.staging." + std::to_string(second)), kWatchdogTimeoutS));
  EXPECT_EQ(listing(out.parent_path()), (std::vector<std::string>{"out"}));
  EXPECT_EQ(listing(out), (std::vector<std::string>{".opo_output", "kept.txt"}));
  fs::remove_all(root);
}

TEST(OutputSet, BadFoldersAreRejectedBeforeAnythingIsWritten) {
  const fs::path root = fs::temp_directory_path() / "opo_test_output_set_bad";
  fs::remove_all(root);
  fs::create_directories(root);
  ASSERT_TRUE(write_file_atomic((root / "file").string(), "f").is_ok());
  auto on_file = OutputSet::begin((root / "file").string());
  ASSERT_FALSE(on_file.is_ok());
  EXPECT_NE(on_file.status().message().find("exists and is not a directory"), std::string::npos);
  auto under_file = OutputSet::begin((root / "file" / "out").string());
  EXPECT_FALSE(under_file.is_ok());
  EXPECT_FALSE(OutputSet::begin("").is_ok());
  // A folder of someone's files is never replaced.
  fs::create_directories(root / "mine");
  ASSERT_TRUE(write_file_atomic((root / "mine" / "thesis.tex").string(), "t").is_ok());
  auto mine = OutputSet::begin((root / "mine").string());
  ASSERT_FALSE(mine.is_ok());
  EXPECT_NE(mine.status().message().find("not an opo run's"), std::string::npos) << mine.status().message();
  EXPECT_EQ(listing(root), (std::vector<std::string>{"file", "mine"}));
  EXPECT_EQ(listing(root / "mine"), (std::vector<std::string>{"thesis.tex"}));
  fs::remove_all(root);
}

}  // namespace
}  // namespace opo
