// A test's figures into its XML report (ctest --output-junit, or --gtest_output=xml), next to
// the assertions that bound them: test::record("summary", "path %.2f m", path). A key recorded
// again in the same test (a loop over cases) keeps every value, joined by " | ".
#pragma once

#include <gtest/gtest.h>

#include <cstdarg>
#include <cstdio>
#include <map>
#include <string>

namespace opo::test {

inline void record(const std::string& key, const char* format, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  std::string text(buffer);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  // gtest keeps a property's last value only: the values so far, per test and key.
  static std::map<std::string, std::string> values;
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string id = test ? std::string(test->test_suite_name()) + "." + test->name() + "/" + key : key;
  std::string& joined = values[id];
  joined = joined.empty() ? text : joined + " | " + text;
  ::testing::Test::RecordProperty(key, joined);
}

}  // namespace opo::test
