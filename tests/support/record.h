// A test's figures into its XML report (ctest --output-junit, or --gtest_output=xml), next to
// the assertions that bound them: test::record("summary", "path %.2f m", path).
#pragma once

#include <gtest/gtest.h>

#include <cstdarg>
#include <cstdio>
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
  ::testing::Test::RecordProperty(key, text);
}

}  // namespace opo::test
