// Batch evaluation: the job list (scene lists, seeds, shards) and the paired summary against a
// slow reference computed here from its definition.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "opo/eval/batch.h"
#include "opo/eval/batch_summary.h"

namespace opo {
namespace {

constexpr double kTightTol = 1e-12;      // same arithmetic, different order
constexpr double kTableTol = 5e-4;       // printed t tables have 3 decimals

TEST(EvalBatch, SceneListsExpandRangesAndPerSceneSeeds) {
  auto s = parse_scene_list("bedroom@1-3, suv ,generated:4-6,generated:10", "--scenes");
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  ASSERT_EQ(s->size(), 6u);
  EXPECT_EQ((*s)[0].scene, "bedroom");
  EXPECT_EQ((*s)[0].seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ((*s)[1].scene, "suv");
  EXPECT_TRUE((*s)[1].seeds.empty());
  EXPECT_EQ((*s)[2].scene, "generated:4");
  EXPECT_EQ((*s)[4].scene, "generated:6");
  EXPECT_EQ((*s)[5].scene, "generated:10");
  auto plus = parse_scene_list("bedroom@1-2+7", "--scenes");
  ASSERT_TRUE(plus.is_ok());
  EXPECT_EQ((*plus)[0].seeds, (std::vector<std::uint64_t>{1, 2, 7}));
}

TEST(EvalBatch, BadListsAreUsageErrorsNamingTheFlagAndEntry) {
  for (const char* bad : {"", "bedroom,,suv", "generated:5-2", "generated:x", "bedroom,bedroom", "generated:1-3,generated:2",
                          "bedroom@", "bedroom@3-1", "generated:-1"}) {
    auto s = parse_scene_list(bad, "--scenes");
    ASSERT_FALSE(s.is_ok()) << bad;
    EXPECT_TRUE(s.status().is_usage_error()) << bad;
    EXPECT_NE(s.status().message().find("--scenes"), std::string::npos) << s.status().message();
  }
  for (const char* bad : {"", "1,,2", "-1", "1-", "a", "3-1", "1,1", "0-100000"}) {
    auto s = parse_seed_list(bad, "--seeds");
    EXPECT_FALSE(s.is_ok()) << bad;
  }
  auto seeds = parse_seed_list("1-3,7", "--seeds");
  ASSERT_TRUE(seeds.is_ok());
  EXPECT_EQ(*seeds, (std::vector<std::uint64_t>{1, 2, 3, 7}));
  EXPECT_FALSE(parse_method_list("opo,spiral", "--methods").is_ok());
  EXPECT_FALSE(parse_method_list("opo,opo", "--methods").is_ok());
  for (const char* bad : {"0/2", "3/2", "1", "1/0", "a/b", "1/2/3", "-1/2"}) EXPECT_FALSE(parse_shard(bad, "--shard").is_ok()) << bad;
}

TEST(EvalBatch, JobsAreSceneMajorWithStableIds) {
  auto scenes = parse_scene_list("bedroom@2-3,generated:7", "--scenes");
  ASSERT_TRUE(scenes.is_ok());
  auto jobs = make_jobs(*scenes, {1}, {"opo", "orbit"});
  ASSERT_TRUE(jobs.is_ok());
  std::vector<std::string> ids;
  for (const EvalJob& j : *jobs) ids.push_back(j.id());
  EXPECT_EQ(ids, (std::vector<std::string>{"bedroom_seed2_opo", "bedroom_seed2_orbit", "bedroom_seed3_opo",
                                           "bedroom_seed3_orbit", "generated-7_seed1_opo", "generated-7_seed1_orbit"}));
  // Scene files whose names differ only outside [A-Za-z0-9._-] would share a folder.
  // A scene file is named by its file name; two whose names differ only outside
  // [A-Za-z0-9._-], or sit in different folders, would share a run folder.
  EXPECT_EQ((EvalJob{"rooms/my study.yaml", 4, "opo"}.id()), "my-study_seed4_opo");
  auto clash = make_jobs({{"x/a b.yaml", {}}, {"y/a:b.yaml", {}}}, {1}, {"opo"});
  ASSERT_FALSE(clash.is_ok());
  EXPECT_NE(clash.status().message().find("a-b_seed1_opo"), std::string::npos);
}

TEST(EvalBatch, ShardsPartitionTheJobList) {
  auto scenes = parse_scene_list("generated:1-7", "--scenes");
  ASSERT_TRUE(scenes.is_ok());
  auto jobs = make_jobs(*scenes, {1, 2}, {"opo", "orbit"});
  ASSERT_TRUE(jobs.is_ok());
  for (int n : {1, 2, 3, 5, 28, 40}) {
    std::multiset<std::string> all;
    std::size_t largest = 0, smallest = jobs->size();
    for (int k = 1; k <= n; ++k) {
      const auto part = shard_jobs(*jobs, {k, n});
      largest = std::max(largest, part.size());
      smallest = std::min(smallest, part.size());
      for (const EvalJob& j : part) all.insert(j.id());
    }
    EXPECT_EQ(all.size(), jobs->size()) << n;  // every job once
    for (const EvalJob& j : *jobs) EXPECT_EQ(all.count(j.id()), 1u) << n;
    EXPECT_LE(largest - smallest, 1u) << n;  // balanced
  }
}

TEST(EvalBatch, StudentTQuantilesMatchTheTable) {
  // Two-sided 95 %: t_{0.975, dof} from any statistics table.
  const std::map<int, double> table = {{1, 12.706}, {2, 4.303}, {5, 2.571}, {10, 2.228}, {22, 2.074}, {30, 2.042}};
  for (const auto& [dof, t] : table) EXPECT_NEAR(student_t_975(dof), t, kTableTol) << dof;
  EXPECT_NEAR(student_t_975(100000), 1.95996, kTableTol);
  EXPECT_TRUE(std::isnan(student_t_975(0)));
}

EvalRunRecord ok_run(const std::string& scene, std::uint64_t seed, const std::string& method, double v) {
  EvalRunRecord r;
  r.job = {scene, seed, method};
  r.ok = true;
  for (const EvalMetric& m : eval_metrics()) r.metrics[m.key] = v;
  r.wall_time_s = 10;
  return r;
}

TEST(EvalBatch, SummaryPairsPerSceneAndMatchesTheDefinition) {
  // Scene a: two seeds (diffs 1 and 3 -> 2); scene b: one seed (diff -1); scene c: diff 0.5; the
  // orbit run of c's seed 2 failed, so that seed's pair is left out.
  auto scenes = parse_scene_list("a@1-2,b,c@1-2", "--scenes");
  ASSERT_TRUE(scenes.is_ok());
  auto jobs = make_jobs(*scenes, {1}, {"opo", "orbit"});
  ASSERT_TRUE(jobs.is_ok());
  std::vector<EvalRunRecord> recs = {ok_run("a", 1, "opo", 11), ok_run("a", 1, "orbit", 10), ok_run("a", 2, "opo", 8),
                                     ok_run("a", 2, "orbit", 5),  ok_run("b", 1, "opo", 4),   ok_run("b", 1, "orbit", 5),
                                     ok_run("c", 1, "opo", 2.5),  ok_run("c", 1, "orbit", 2), ok_run("c", 2, "opo", 100)};
  EvalRunRecord failed;
  failed.job = {"c", 2, "orbit"};
  failed.reason = "planner: infeasible | no loop";
  recs.push_back(failed);
  const EvalSummary s = summarize_batch(*jobs, recs, "full");
  EXPECT_EQ(s.jobs, 10);
  EXPECT_EQ(s.finished, 10);
  EXPECT_EQ(s.failed, 1);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_EQ(s.failures[0].job.id(), "c_seed2_orbit");
  ASSERT_EQ(s.scenes.size(), 3u);
  EXPECT_EQ(s.scenes[0].pairs, 2);
  EXPECT_EQ(s.scenes[2].pairs, 1);

  // The reference: per-scene mean differences d = {2, -1, 0.5}, mean, sample sd, t_{0.975, 2}.
  const std::vector<double> d = {2.0, -1.0, 0.5};
  double mean = 0;
  for (double x : d) mean += x / 3.0;
  double var = 0;
  for (double x : d) var += (x - mean) * (x - mean) / 2.0;
  const double half = 4.302652729911275 * std::sqrt(var / 3.0);
  ASSERT_EQ(s.stats.size(), eval_metrics().size());
  for (const EvalPairedStat& st : s.stats) {
    EXPECT_EQ(st.scenes, 3);
    EXPECT_NEAR(st.mean_diff, mean, kTightTol) << st.metric.key;
    EXPECT_NEAR(st.ci_low, mean - half, 1e-9) << st.metric.key;
    EXPECT_NEAR(st.ci_high, mean + half, 1e-9) << st.metric.key;
    EXPECT_NEAR(st.mean_ours, (9.5 + 4 + 2.5) / 3.0, kTightTol);
    EXPECT_NEAR(st.mean_orbit, (7.5 + 5 + 2) / 3.0, kTightTol);
    // Ours is better where the difference has the metric's sign: IoU up, errors down.
    if (st.metric.higher_is_better) {
      EXPECT_EQ(st.wins, 2);
      EXPECT_EQ(st.losses, 1);
    } else {
      EXPECT_EQ(st.wins, 1);
      EXPECT_EQ(st.losses, 2);
    }
    EXPECT_NEAR(st.win_rate, st.wins / 3.0, kTightTol);
  }
  const std::string md = summary_markdown(s, "opo eval --scenes a@1-2,b,c@1-2 --out X", "summary.png");
  EXPECT_NE(md.find("c_seed2_orbit | planner: infeasible \\| no loop |"), std::string::npos) << md;
  EXPECT_NE(md.find("Fidelity: full"), std::string::npos);
  const std::string quick = summary_markdown(summarize_batch(*jobs, recs, "quick"), "x", "");
  EXPECT_NE(quick.find("**Fidelity: quick.**"), std::string::npos);
}

TEST(EvalBatch, PairsWithoutAContactAreSummarisedApart) {
  // Scene a: seed 1 without contacts (diff 2), seed 2 with an orbit contact (left out); scene b:
  // an opo contact (left out whole); scene c: no contacts (diff -1).
  auto jobs = make_jobs({{"a", {1, 2}}, {"b", {}}, {"c", {}}}, {1}, {"opo", "orbit"});
  ASSERT_TRUE(jobs.is_ok());
  auto run = [](const std::string& scene, std::uint64_t seed, const std::string& method, double v, double contacts) {
    EvalRunRecord r = ok_run(scene, seed, method, v);
    r.metrics["contacts"] = contacts;
    return r;
  };
  const EvalSummary s = summarize_batch(
      *jobs,
      {run("a", 1, "opo", 12, 0), run("a", 1, "orbit", 10, 0), run("a", 2, "opo", 9, 0), run("a", 2, "orbit", 1, 2),
       run("b", 1, "opo", 3, 1), run("b", 1, "orbit", 5, 0), run("c", 1, "opo", 4, 0), run("c", 1, "orbit", 5, 0)},
      "full");
  ASSERT_EQ(s.scenes.size(), 3u);
  ASSERT_EQ(s.scenes_contact_free.size(), 2u);
  EXPECT_EQ(s.scenes_contact_free[0].scene, "a");
  EXPECT_EQ(s.scenes_contact_free[0].pairs, 1);
  EXPECT_EQ(s.scenes_contact_free[1].scene, "c");
  for (const EvalPairedStat& st : s.stats_contact_free) {
    if (st.metric.key != "motion_time_s") continue;
    EXPECT_EQ(st.scenes, 2);
    EXPECT_NEAR(st.mean_diff, 0.5, kTightTol);  // (2 + -1) / 2
    EXPECT_NEAR(st.mean_ours, 8.0, kTightTol);
    EXPECT_NEAR(st.mean_orbit, 7.5, kTightTol);
  }
  const std::string md = summary_markdown(s, "x", "");
  EXPECT_NE(md.find("## Pairs without a contact"), std::string::npos) << md;
  EXPECT_NE(md.find("(2 of 3 scenes)"), std::string::npos) << md;
  EXPECT_EQ(summary_json(s)["paired_contact_free"].size(), eval_metrics().size());
}

TEST(EvalBatch, TiesCountHalfAndLoneScenesHaveNoInterval) {
  auto jobs = make_jobs({{"a", {}}}, {1}, {"opo", "orbit"});
  ASSERT_TRUE(jobs.is_ok());
  const EvalSummary s = summarize_batch(*jobs, {ok_run("a", 1, "opo", 3), ok_run("a", 1, "orbit", 3)}, "full");
  for (const EvalPairedStat& st : s.stats) {
    EXPECT_EQ(st.ties, 1);
    EXPECT_DOUBLE_EQ(st.win_rate, 0.5);
    EXPECT_TRUE(std::isnan(st.ci_low));
  }
  const json::Json j = summary_json(s);
  EXPECT_TRUE(j["paired"][0]["ci95"][0].is_null());
}

TEST(EvalBatch, MissingRunsAndSingleMethodBatches) {
  auto jobs = make_jobs({{"a", {}}, {"b", {}}}, {1}, {"opo"});
  ASSERT_TRUE(jobs.is_ok());
  const EvalSummary s = summarize_batch(*jobs, {ok_run("a", 1, "opo", 3)}, "full");
  EXPECT_EQ(s.missing, (std::vector<std::string>{"b_seed1_opo"}));
  EXPECT_TRUE(s.stats.empty());  // nothing to pair
  EXPECT_DOUBLE_EQ(s.method_means.at("opo").at("ate_rmse_m"), 3.0);
  EXPECT_NE(summary_markdown(s, "x", "").find("b_seed1_opo"), std::string::npos);
}

TEST(EvalBatch, ComparisonPairsOneMethodAcrossBatchesBySceneAndSeed) {
  // Before / after of opo: scene a's seeds change by +1 and +3 (scene mean +2), scene b's by -1;
  // orbit runs, runs missing from one batch and failed runs are left out.
  const std::vector<EvalRunRecord> before = {ok_run("a", 1, "opo", 10), ok_run("a", 2, "opo", 5), ok_run("b", 1, "opo", 5),
                                             ok_run("a", 1, "orbit", 50), ok_run("c", 1, "opo", 7)};
  EvalRunRecord failed;
  failed.job = {"b", 2, "opo"};
  std::vector<EvalRunRecord> after = {ok_run("a", 1, "opo", 11), ok_run("a", 2, "opo", 8), ok_run("b", 1, "opo", 4),
                                      ok_run("a", 1, "orbit", 0), ok_run("d", 1, "opo", 1)};
  after.push_back(failed);
  const EvalComparison c = compare_batches(before, after, "opo");
  EXPECT_EQ(c.pairs, 3);
  ASSERT_EQ(c.scenes.size(), 2u);
  EXPECT_EQ(c.scenes[0].scene, "a");
  EXPECT_EQ(c.scenes[0].pairs, 2);
  const double mean = (2.0 - 1.0) / 2.0, sd = std::sqrt(((2.0 - mean) * (2.0 - mean) + (-1.0 - mean) * (-1.0 - mean)) / 1.0);
  const double half = 12.706204736174698 * sd / std::sqrt(2.0);  // t_{0.975, 1}
  ASSERT_EQ(c.stats.size(), eval_metrics().size());
  for (const EvalPairedStat& st : c.stats) {
    EXPECT_NEAR(st.mean_diff, mean, kTightTol) << st.metric.key;
    EXPECT_NEAR(st.mean_ours, (9.5 + 4.0) / 2.0, kTightTol);   // after
    EXPECT_NEAR(st.mean_orbit, (7.5 + 5.0) / 2.0, kTightTol);  // before
    EXPECT_NEAR(st.ci_high - st.ci_low, 2 * half, 1e-9);
  }
  const std::string md = comparison_markdown(c, "opo eval compare B A --method opo");
  EXPECT_NE(md.find("after - before [95 % CI]"), std::string::npos) << md;
  EXPECT_EQ(compare_batches(before, after, "orbit").pairs, 1);
}

TEST(EvalBatch, PlansAreCountedByThePlannersVerdict) {
  // Three plans (metrics.json's counts): one complete; one incomplete with the infeasibility
  // reported and stopped by a contact; one incomplete without (the optimiser fell short).
  EvalRunRecord r = ok_run("a", 1, "opo", 1.0);
  json::Json metrics = json::Json::object();
  for (const auto& [k, v] : r.metrics) metrics[k] = v;
  metrics["plans"] = 3;
  metrics["plans_complete"] = 1;
  metrics["plans_infeasible"] = 1;
  metrics["contacts"] = 1;
  auto back = parse_run_record(run_record_json(r), &metrics, "run.json");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(back->plans.plans, 3);
  EXPECT_EQ(back->plans.complete, 1);
  EXPECT_EQ(back->plans.infeasible, 1);
  EXPECT_EQ(back->plans.short_of_complete, 1);
  EXPECT_EQ(back->plans.contacts, 1);
  // Summed per method in the summary, and tabled with shares.
  auto jobs = make_jobs({{"a", {}}, {"b", {}}}, {1}, {"opo"});
  ASSERT_TRUE(jobs.is_ok());
  EvalRunRecord b = *back;
  b.job.scene = "b";
  const EvalSummary s = summarize_batch(*jobs, {*back, b}, "full");
  EXPECT_EQ(s.plans.at("opo").plans, 6);
  EXPECT_EQ(s.plans.at("opo").complete, 2);
  const std::string md = summary_markdown(s, "x", "");
  EXPECT_NE(md.find("| complete | 2 (33.3 %) |"), std::string::npos) << md;
  EXPECT_EQ(summary_json(s)["plans"]["opo"]["infeasible_reported"].get<int>(), 2);
}

TEST(EvalBatch, RunRecordsRoundTripAndRejectMalformedOnes) {
  EvalRunRecord r = ok_run("generated:3", 2, "orbit", 1.5);
  json::Json metrics = json::Json::object();
  for (const auto& [k, v] : r.metrics) metrics[k] = v;
  auto back = parse_run_record(run_record_json(r), &metrics, "run.json");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(back->job.id(), r.job.id());
  EXPECT_EQ(back->metrics, r.metrics);
  EXPECT_FALSE(parse_run_record(run_record_json(r), nullptr, "run.json").is_ok());  // ok without metrics
  metrics.erase("ate_rmse_m");
  auto missing = parse_run_record(run_record_json(r), &metrics, "x/run.json");
  ASSERT_FALSE(missing.is_ok());
  EXPECT_NE(missing.status().message().find("ate_rmse_m"), std::string::npos);
  EXPECT_FALSE(parse_run_record({{"scene", "a"}, {"seed", -1}, {"method", "opo"}, {"status", "ok"}}, &metrics, "r").is_ok());
  EXPECT_FALSE(parse_run_record({{"scene", "a"}, {"seed", 1}, {"method", "opo"}, {"status", "done"}}, &metrics, "r").is_ok());
}

}  // namespace
}  // namespace opo
