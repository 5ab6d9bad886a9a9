// The config field machinery (core/config_fields.h) on a toy config: reading, writing, range
// checks, constraints between fields and the messages' file:line:key.
#include "opo/core/config_fields.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace opo {
namespace {

enum class Shape { kBox, kSphere };

struct Inner {
  int count = 3;
  Status validate() const;
};
struct Toy {
  double gain = 0.5;
  std::uint64_t seed = 7;
  unsigned small = 2;
  bool on = true;
  Shape shape = Shape::kBox;
  std::vector<double> gates = {0.3, 0.1};
  Inner inner;
  std::vector<Inner> parts;
  std::string name = "toy";
  Status validate() const;
};

template <class C, class V>
void visit_inner(C& c, V& v) {
  v("count", c.count, config::at_least(1));
}
template <class C, class V>
void visit_toy(C& c, V& v) {
  v("gain", c.gain, config::in(0.0, 1.0));
  v("seed", c.seed);
  v("small", c.small);
  v("on", c.on);
  v.choice("shape", c.shape, {"box", "sphere"});
  v("gates", c.gates, config::positive());
  v.require(!c.gates.empty(), "gates", "needs at least one gate");
  v("inner", c.inner);
  v("parts", c.parts);
  v("name", c.name);
}
void read_config(const yaml::Reader& r, Inner* c);
void write_config(ConfigWriter& w, const Inner& c);
void read_config(const yaml::Reader& r, Toy* c);
void write_config(ConfigWriter& w, const Toy& c);
OPO_CONFIG_IO(Inner, visit_inner)
OPO_CONFIG_IO(Toy, visit_toy)

// The message of reading `text` as toy.yaml, or "" when it reads.
std::string error_of(const std::string& text, Toy* out = nullptr) {
  Toy c;
  try {
    read_config(yaml::Reader::parse(text, "toy.yaml"), &c);
  } catch (const yaml::ConfigError& e) {
    return e.what();
  }
  if (out) *out = c;
  return "";
}

TEST(Config, KeysPresentOverrideAndTheRestKeepTheirValues) {
  Toy c;
  ASSERT_EQ(error_of("gain: 0.25\nshape: sphere\ninner: {count: 5}\n", &c), "");
  EXPECT_EQ(c.gain, 0.25);
  EXPECT_EQ(c.shape, Shape::kSphere);
  EXPECT_EQ(c.inner.count, 5);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.gates, (std::vector<double>{0.3, 0.1}));
  EXPECT_EQ(error_of(""), "");  // an empty file changes nothing
}

TEST(Config, WrittenYamlReadsBackToTheSameConfig) {
  Toy c;
  c.gain = 0.123456789012345;  // every digit survives
  c.seed = 18446744073709551615ull;
  c.on = false;
  c.shape = Shape::kSphere;
  c.gates = {0.5, 0.25, 0.125};
  c.inner.count = 9;
  c.parts = {Inner{4}, Inner{5}};
  c.name = "a toy: with a colon";
  const std::string yaml = config_to_yaml(c);
  Toy back;
  ASSERT_EQ(error_of(yaml, &back), "") << yaml;
  EXPECT_EQ(config_to_yaml(back), yaml);
  EXPECT_EQ(back.gain, c.gain);
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.inner.count, 9);
  ASSERT_EQ(back.parts.size(), 2u);
  EXPECT_EQ(back.parts[1].count, 5);
  EXPECT_EQ(back.name, c.name);
}

TEST(Config, ErrorsNameFileLineColumnAndKey) {
  struct Case {
    const char* yaml;
    const char* message;
  };
  for (const Case& k : {Case{"gian: 0.2\n", "toy.yaml:1:1: gian: unknown key 'gian'"},
                        Case{"inner:\n  cuont: 2\n", "toy.yaml:2:3: inner.cuont: unknown key 'cuont'"},
                        Case{"gain: high\n", "toy.yaml:1:7: gain: expected a number, got 'high'"},
                        Case{"gain: 1.5\n", "toy.yaml:1:7: gain: must be in [0, 1], got 1.5"},
                        Case{"gain: .nan\n", "toy.yaml:1:7: gain: expected a finite number"},
                        Case{"seed: -1\n", "toy.yaml:1:7: seed: expected an integer in [0, 18446744073709551615], got '-1'"},
                        Case{"small: 4294967296\n", "toy.yaml:1:8: small: expected an integer in [0, 4294967295]"},
                        Case{"on: maybe\n", "toy.yaml:1:5: on: expected true or false, got 'maybe'"},
                        Case{"shape: cone\n", "toy.yaml:1:8: shape: expected one of box|sphere, got 'cone'"},
                        Case{"gates: [0.1, -0.2]\n", "toy.yaml:1:14: gates[1]: must be > 0, got -0.2"},
                        Case{"gates: []\n", "toy.yaml:1:8: gates: needs at least one gate"},
                        Case{"inner: {count: 0}\n", "toy.yaml:1:16: inner.count: must be >= 1, got 0"},
                        Case{"parts:\n  - count: 2\n  - count: -1\n", "toy.yaml:3:12: parts[1].count: must be >= 1, got -1"},
                        Case{"parts: {count: 2}\n", "toy.yaml:1:8: parts: expected a list"},
                        Case{"gain: 0.2\nname: a\ngain: 0.3\n", "toy.yaml:3:1: gain: duplicate key 'gain' (first at line 1)"},
                        Case{"inner:\n  count: 2\n  count: 3\n", "toy.yaml:3:3: inner.count: duplicate key 'count' (first at line 2)"}}) {
    const std::string e = error_of(k.yaml);
    EXPECT_NE(e.find(k.message), std::string::npos) << k.yaml << " -> " << e;
  }
}

TEST(Config, ValidateNamesTheKeyOfAValueSetInCode) {
  Toy c;
  EXPECT_TRUE(c.validate().is_ok());
  c.inner.count = -2;
  EXPECT_EQ(c.validate().message(), "inner: count: must be >= 1, got -2");
  c.inner.count = 1;
  c.parts = {Inner{1}, Inner{0}};
  EXPECT_EQ(c.validate().message(), "parts[1]: count: must be >= 1, got 0");
  c.parts.clear();
  c.gates.clear();
  EXPECT_EQ(c.validate().message(), "gates: needs at least one gate");
}

}  // namespace
}  // namespace opo
