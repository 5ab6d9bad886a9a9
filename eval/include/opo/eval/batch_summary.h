// A batch's summary: per metric, the means of the optimised method (opo) and the orbiting
// baseline, their paired difference ours - orbiting with a Student-t 95 % confidence interval
// over scenes, and the win rate over scenes. A scene's value is the mean over its seeds where both
// methods finished (a pair); failed runs are listed with their reasons and leave their pair out.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "opo/core/json.h"
#include "opo/eval/batch.h"

namespace opo {

// A metric of the summary: its key in a run's metrics.json and which way is better.
struct EvalMetric {
  std::string key, label;
  bool higher_is_better = false;
  int decimals = 3;  // shown in summary.md
};
// size IoU, 3D IoU, translation, rotation, chassis path, motion time, self-observation frames,
// tracking fallback frames, ATE, then collisions, floor contacts and missed objects.
const std::vector<EvalMetric>& eval_metrics();

// One job's outcome as the batch folder records it (run.json and metrics.json).
struct EvalRunRecord {
  EvalJob job;
  bool ok = false;
  std::string reason;                     // why it failed
  std::map<std::string, double> metrics;  // eval_metrics() keys (ok runs)
  std::map<std::string, int> fallback_causes;  // metrics.json tracking_fallback_causes, when present
  // The run's observation plans by the planner's own verdict (metrics.json targets): complete,
  // incomplete with an infeasibility reported, incomplete because the optimiser fell short; and
  // those the robot stopped short of their end at a contact; and the replans (not plans above:
  // a target's plans count once, by the last one's verdict).
  struct PlanCounts {
    int plans = 0, complete = 0, infeasible = 0, short_of_complete = 0, contacts = 0, replans = 0;
  };
  PlanCounts plans;
  double wall_time_s = 0.0;
};
// run.json's content for a finished job (metrics.json is the run's own file beside it).
json::Json run_record_json(const EvalRunRecord& r);
// From run.json and, for an ok run, metrics.json's parsed content; errors name `where`.
Result<EvalRunRecord> parse_run_record(const json::Json& run, const json::Json* metrics, const std::string& where);

struct EvalPairedStat {
  EvalMetric metric;
  int scenes = 0;  // scenes with at least one pair
  double mean_ours = 0, mean_orbit = 0, mean_diff = 0;
  double ci_low = 0, ci_high = 0;  // NaN with fewer than 2 scenes
  int wins = 0, ties = 0, losses = 0;  // over scenes, for ours
  double win_rate = 0;                 // (wins + ties / 2) / scenes
};

struct EvalSceneResult {
  std::string scene;
  int pairs = 0;
  std::map<std::string, double> ours, orbit, diff;  // means over the scene's pairs
};

struct EvalSummary {
  std::string fidelity;  // the config's sim.fidelity label (full | quick)
  int jobs = 0, finished = 0, failed = 0;  // jobs of the batch; finished includes failed
  std::vector<EvalRunRecord> failures;
  std::vector<std::string> missing;        // jobs of the batch without a record
  std::vector<EvalPairedStat> stats;       // empty unless both methods ran
  std::vector<EvalSceneResult> scenes;     // scenes with pairs, in job order
  // The same over the pairs where neither run stopped a plan at a contact: both methods drove
  // every plan to its end, so path and motion time compare whole jobs (a plan that ends at a
  // contact takes less time). Empty unless both methods ran.
  std::vector<EvalPairedStat> stats_contact_free;
  std::vector<EvalSceneResult> scenes_contact_free;
  std::map<std::string, std::map<std::string, double>> method_means;  // method -> key -> mean over its ok runs
  std::map<std::string, int> ok_runs;      // method -> ok runs
  // method -> fallback cause -> frames, summed over the method's ok runs (issue: why tracking
  // gives up; eval/sim_metrics.h FallbackCause).
  std::map<std::string, std::map<std::string, int>> fallback_causes;
  std::map<std::string, EvalRunRecord::PlanCounts> plans;  // method -> summed over its ok runs
  double wall_time_s = 0.0;                // sum of the runs' wall times
};

// `jobs` is the batch's job list (its order is the summary's); `records` the outcomes found.
EvalSummary summarize_batch(const std::vector<EvalJob>& jobs, const std::vector<EvalRunRecord>& records,
                            const std::string& fidelity);
json::Json summary_json(const EvalSummary& s);
// `command` is shown as the command that regenerates the summary; `figure` is the PNG's file name.
std::string summary_markdown(const EvalSummary& s, const std::string& command, const std::string& figure);

// Per metric over scenes' paired differences (EvalSceneResult::diff): the summary's statistics.
std::vector<EvalPairedStat> paired_stats(const std::vector<EvalSceneResult>& scenes);

// One method's runs in two batches, paired by scene and seed: the change after - before, per
// metric with the batch summary's statistics - how a method change is judged. In `scenes`, ours
// holds the after batch's means and orbit the before batch's.
struct EvalComparison {
  std::string method;
  int pairs = 0;  // runs finished in both batches
  std::vector<EvalSceneResult> scenes;
  std::vector<EvalPairedStat> stats;  // mean_ours = after, mean_orbit = before
};
EvalComparison compare_batches(const std::vector<EvalRunRecord>& before, const std::vector<EvalRunRecord>& after,
                               const std::string& method);
std::string comparison_markdown(const EvalComparison& c, const std::string& command);

// `v` with `decimals` digits (a sign in front when `sign`), `missing` for NaN or infinity: the
// summary's numbers in summary.md, the figure and the terminal.
std::string format_value(double v, int decimals, bool sign = false, const char* missing = "-");

// Two-sided 95 % Student-t quantile for `dof` degrees of freedom (t_{0.975, dof}).
double student_t_975(int dof);

}  // namespace opo
