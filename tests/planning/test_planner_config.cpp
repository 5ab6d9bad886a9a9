#include "opo/planning/planner_config.h"

#include <gtest/gtest.h>

namespace opo {
namespace {

TEST(PlannerConfig, DefaultsValidateAndRoundTrip) {
  const PlannerConfig d;
  EXPECT_TRUE(d.validate().is_ok());
  auto back = parse_planner_config(planner_config_to_yaml(d), "used.yaml");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(planner_config_to_yaml(*back), planner_config_to_yaml(d));
  EXPECT_TRUE(parse_planner_config("", "empty.yaml").is_ok());
}

TEST(PlannerConfig, ErrorsNameFileLineAndKey) {
  auto unknown = parse_planner_config("num_states: 100\nsigma_completness_px: 3\n", "p.yaml");
  ASSERT_FALSE(unknown.is_ok());
  EXPECT_NE(unknown.status().message().find("p.yaml:2:"), std::string::npos) << unknown.status().message();
  EXPECT_NE(unknown.status().message().find("p.yaml:2:1: sigma_completness_px: unknown key 'sigma_completness_px'"), std::string::npos);
  auto type = parse_planner_config("num_states: many\n", "p.yaml");
  EXPECT_NE(type.status().message().find("num_states: expected an integer"), std::string::npos);
  auto mode = parse_planner_config("completeness_mode: fancy\n", "p.yaml");
  EXPECT_NE(mode.status().message().find("expected one of aspect_fit|hinge"), std::string::npos);
  auto range = parse_planner_config("num_states: 3\n", "p.yaml");
  EXPECT_NE(range.status().message().find("p.yaml:1:13: num_states: must be in [8, 5000], got 3"), std::string::npos)
      << range.status().message();
  auto sigma = parse_planner_config("sigma_end: 0\n", "p.yaml");
  ASSERT_FALSE(sigma.is_ok());
  EXPECT_NE(sigma.status().message().find("p.yaml:1:12: sigma_end: must be > 0, got 0"), std::string::npos)
      << sigma.status().message();
  PlannerConfig bad;
  bad.qc_arm = -1;  // validate() names the key of a value set in code
  EXPECT_NE(bad.validate().message().find("qc_arm: must be > 0, got -1"), std::string::npos) << bad.validate().message();
  auto hinge = parse_planner_config("completeness_mode: hinge\nend_mode: pose_and_zero_velocity\n", "p.yaml");
  ASSERT_TRUE(hinge.is_ok());
  EXPECT_EQ(hinge->completeness_mode, CompletenessMode::kHinge);
  EXPECT_EQ(hinge->end_mode, EndMode::kPoseAndZeroVelocity);
}

}  // namespace
}  // namespace opo

namespace opo {
namespace {

TEST(PlannerConfig, ReadsThePlannerSectionOfTheCommonSchema) {
  auto c = parse_planner_config("slam:\n  track: false\nplanner:\n  num_states: 120\n", "all.yaml");
  ASSERT_TRUE(c.is_ok()) << c.status().message();
  EXPECT_EQ(c->num_states, 120);
  auto bad = parse_planner_config("planner:\n  num_states: 120\nplaner: {}\n", "all.yaml");
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("all.yaml:3:1: planer: unknown key"), std::string::npos) << bad.status().message();
  auto inner = parse_planner_config("planner:\n  num_sates: 120\n", "all.yaml");
  ASSERT_FALSE(inner.is_ok());
  EXPECT_NE(inner.status().message().find("all.yaml:2:3: planner.num_sates: unknown key"), std::string::npos)
      << inner.status().message();
}

}  // namespace
}  // namespace opo
