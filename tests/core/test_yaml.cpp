#include "opo/core/yaml.h"

#include <gtest/gtest.h>

namespace opo {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const yaml::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Yaml, ErrorsNameFileLineAndKey) {
  const auto r = yaml::Reader::parse("a: 1\nb:\n  c: abc\n  d: [1, 2]\n", "cfg.yaml");
  EXPECT_DOUBLE_EQ(r.get_double("a"), 1.0);
  const std::string wrong_type = error_of([&] { r.child("b").get_double("c"); });
  EXPECT_NE(wrong_type.find("cfg.yaml:3:"), std::string::npos) << wrong_type;
  EXPECT_NE(wrong_type.find("b.c: expected a number, got 'abc'"), std::string::npos) << wrong_type;
  const std::string missing = error_of([&] { r.child("zzz"); });
  EXPECT_NE(missing.find("missing required key 'zzz'"), std::string::npos) << missing;
  const std::string unknown = error_of([&] { r.expect_map({"a"}); });
  EXPECT_NE(unknown.find("unknown key 'b'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("cfg.yaml:2:"), std::string::npos) << unknown;
  const std::string count = error_of([&] { r.child("b").child("d").as_doubles(3); });
  EXPECT_NE(count.find("b.d: expected 3 numbers, got 2"), std::string::npos) << count;
  EXPECT_DOUBLE_EQ(r.get_double("nope", 4.5), 4.5);
}

TEST(Yaml, SyntaxErrorHasLine) {
  const std::string e = error_of([] { yaml::Reader::parse("a: [1, 2\nb: 3\n", "bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
}

TEST(Yaml, NonFiniteNumbersRejected) {
  const auto r = yaml::Reader::parse("a: .nan\n", "n.yaml");
  EXPECT_NE(error_of([&] { r.get_double("a"); }).find("finite"), std::string::npos);
}

}  // namespace
}  // namespace opo
