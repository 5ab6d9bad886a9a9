#include "opo/eval/batch_summary.h"

#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

namespace opo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fixed(double v, int decimals, bool sign = false) { return format_value(v, decimals, sign); }

// A scene's pair of runs (ours / after, orbit / before) added to its sums; finish_scene turns
// the sums into means and differences.
void add_pair(const std::map<std::string, double>& a, const std::map<std::string, double>& b, EvalSceneResult* sr) {
  ++sr->pairs;
  for (const EvalMetric& m : eval_metrics()) {
    sr->ours[m.key] += a.at(m.key);
    sr->orbit[m.key] += b.at(m.key);
  }
}

void finish_scene(EvalSceneResult* sr) {
  for (const EvalMetric& m : eval_metrics()) {
    sr->ours[m.key] /= sr->pairs;
    sr->orbit[m.key] /= sr->pairs;
    sr->diff[m.key] = sr->ours[m.key] - sr->orbit[m.key];
  }
}

// The paired table's rows: metric, better, both means, difference [CI], win rate (W/T/L).
void stats_rows(const std::vector<EvalPairedStat>& stats, std::ostream& os) {
  for (const EvalPairedStat& st : stats) {
    const int d = st.metric.decimals;
    os << "| " << st.metric.label << " | " << (st.metric.higher_is_better ? "higher" : "lower") << " | "
       << fixed(st.mean_ours, d) << " | " << fixed(st.mean_orbit, d) << " | " << fixed(st.mean_diff, d, true) << " ["
       << fixed(st.ci_low, d, true) << ", " << fixed(st.ci_high, d, true) << "] | " << fixed(st.win_rate, 2) << " ("
       << st.wins << "/" << st.ties << "/" << st.losses << ") |\n";
  }
}

json::Json number_or_null(double v) { return std::isfinite(v) ? json::Json(v) : json::Json(nullptr); }

}  // namespace

std::string format_value(double v, int decimals, bool sign, const char* missing) {
  if (!std::isfinite(v)) return missing;
  std::ostringstream os;
  if (sign) os << std::showpos;
  os << std::fixed << std::setprecision(decimals) << v;
  return os.str();
}

const std::vector<EvalMetric>& eval_metrics() {
  static const std::vector<EvalMetric> metrics = {
      {"mean_size_iou", "size IoU", true, 3},
      {"mean_iou_3d", "3D IoU", true, 3},
      {"mean_trans_err_m", "translation error (m)", false, 3},
      {"mean_rot_err_deg", "rotation error (deg)", false, 2},
      {"chassis_path_length_m", "chassis path (m)", false, 2},
      {"motion_time_s", "motion time (s)", false, 1},
      {"self_observation_frames", "self-observation frames", false, 1},
      {"tracking_fallback_frames", "tracking fallback frames", false, 1},
      {"ate_rmse_m", "ATE RMSE (m)", false, 4},
      {"contacts", "plans stopped by contact", false, 2},
      {"collision_frames", "collision frames", false, 1},
      {"floor_contact_frames", "floor contact frames", false, 1},
      {"objects_missed", "objects missed", false, 2},
  };
  return metrics;
}

double student_t_975(int dof) {
  if (dof < 1) return kNaN;
  return boost::math::quantile(boost::math::students_t(static_cast<double>(dof)), 0.975);
}

json::Json run_record_json(const EvalRunRecord& r) {
  json::Json j = {{"scene", r.job.scene}, {"seed", r.job.seed}, {"method", r.job.method},
                  {"status", r.ok ? "ok" : "failed"}, {"wall_time_s", r.wall_time_s}};
  if (!r.ok) j["reason"] = r.reason;
  return j;
}

Result<EvalRunRecord> parse_run_record(const json::Json& run, const json::Json* metrics, const std::string& where) {
  EvalRunRecord r;
  if (!run.is_object() || !run.contains("scene") || !run["scene"].is_string() || !run.contains("seed") ||
      !run["seed"].is_number_unsigned() || !run.contains("method") || !run["method"].is_string() ||
      !run.contains("status") || !run["status"].is_string())
    return Status::parse_error(where + ": expected scene (string), seed (unsigned), method and status (strings)");
  r.job = {run["scene"].get<std::string>(), run["seed"].get<std::uint64_t>(), run["method"].get<std::string>()};
  const std::string status = run["status"].get<std::string>();
  if (status != "ok" && status != "failed") return Status::parse_error(where + ": status must be ok or failed, got '" + status + "'");
  r.ok = status == "ok";
  if (run.contains("reason") && run["reason"].is_string()) r.reason = run["reason"].get<std::string>();
  if (run.contains("wall_time_s") && run["wall_time_s"].is_number()) r.wall_time_s = run["wall_time_s"].get<double>();
  if (!r.ok) return r;
  if (!metrics) return Status::parse_error(where + ": an ok run without metrics.json");
  if (metrics->contains("tracking_fallback_causes") && (*metrics)["tracking_fallback_causes"].is_object())
    for (const auto& [cause, n] : (*metrics)["tracking_fallback_causes"].items())
      if (n.is_number_integer()) r.fallback_causes[cause] = n.get<int>();
  // The run's own plan counts (sim_metrics.h); absent in runs from before they existed: 0.
  auto count = [&](const char* key) {
    return metrics->contains(key) && (*metrics)[key].is_number_integer() ? (*metrics)[key].get<int>() : 0;
  };
  r.plans.plans = count("plans");
  r.plans.complete = count("plans_complete");
  r.plans.infeasible = count("plans_infeasible");
  r.plans.short_of_complete = std::max(0, r.plans.plans - r.plans.complete - r.plans.infeasible);
  r.plans.contacts = count("contacts");
  r.plans.replans = count("replans");
  for (const EvalMetric& m : eval_metrics()) {
    auto v = json::get_number(*metrics, m.key, where + " metrics.json");
    if (!v) return v.status();
    r.metrics[m.key] = *v;
  }
  return r;
}

// Per metric over the scenes' paired differences: means, Student-t 95 % CI, wins / ties / losses.
std::vector<EvalPairedStat> paired_stats(const std::vector<EvalSceneResult>& scenes) {
  std::vector<EvalPairedStat> stats;
  for (const EvalMetric& m : eval_metrics()) {
    EvalPairedStat st;
    st.metric = m;
    st.scenes = static_cast<int>(scenes.size());
    if (st.scenes == 0) {
      st.mean_ours = st.mean_orbit = st.mean_diff = st.ci_low = st.ci_high = st.win_rate = kNaN;
      stats.push_back(st);
      continue;
    }
    for (const EvalSceneResult& sr : scenes) {
      const double d = sr.diff.at(m.key);
      st.mean_ours += sr.ours.at(m.key);
      st.mean_orbit += sr.orbit.at(m.key);
      st.mean_diff += d;
      if (d == 0.0) ++st.ties;
      else if ((d > 0) == m.higher_is_better) ++st.wins;
      else ++st.losses;
    }
    const double n = st.scenes;
    st.mean_ours /= n;
    st.mean_orbit /= n;
    st.mean_diff /= n;
    st.win_rate = (st.wins + 0.5 * st.ties) / n;
    st.ci_low = st.ci_high = kNaN;
    if (st.scenes >= 2) {
      double ss = 0.0;
      for (const EvalSceneResult& sr : scenes) ss += std::pow(sr.diff.at(m.key) - st.mean_diff, 2);
      const double half = student_t_975(st.scenes - 1) * std::sqrt(ss / (n - 1) / n);
      st.ci_low = st.mean_diff - half;
      st.ci_high = st.mean_diff + half;
    }
    stats.push_back(st);
  }
  return stats;
}

EvalSummary summarize_batch(const std::vector<EvalJob>& jobs, const std::vector<EvalRunRecord>& records,
                            const std::string& fidelity) {
  EvalSummary s;
  s.fidelity = fidelity;
  s.jobs = static_cast<int>(jobs.size());
  std::map<std::string, const EvalRunRecord*> by_id;
  for (const EvalRunRecord& r : records) by_id[r.job.id()] = &r;
  std::vector<std::string> scene_order;
  std::set<std::string> methods;
  std::map<std::string, std::map<std::string, std::pair<double, int>>> sums;  // method -> key -> (sum, n)
  for (const EvalJob& j : jobs) {
    if (scene_order.empty() || scene_order.back() != j.scene) scene_order.push_back(j.scene);
    methods.insert(j.method);
    const auto it = by_id.find(j.id());
    if (it == by_id.end()) {
      s.missing.push_back(j.id());
      continue;
    }
    const EvalRunRecord& r = *it->second;
    ++s.finished;
    s.wall_time_s += r.wall_time_s;
    if (!r.ok) {
      ++s.failed;
      s.failures.push_back(r);
      continue;
    }
    ++s.ok_runs[j.method];
    for (const auto& [cause, n] : r.fallback_causes) s.fallback_causes[j.method][cause] += n;
    EvalRunRecord::PlanCounts& pc = s.plans[j.method];
    pc.plans += r.plans.plans;
    pc.complete += r.plans.complete;
    pc.infeasible += r.plans.infeasible;
    pc.short_of_complete += r.plans.short_of_complete;
    pc.contacts += r.plans.contacts;
    pc.replans += r.plans.replans;
    for (const auto& [k, v] : r.metrics) {
      sums[j.method][k].first += v;
      ++sums[j.method][k].second;
    }
  }
  for (const auto& [method, keys] : sums)
    for (const auto& [k, sn] : keys) s.method_means[method][k] = sn.first / sn.second;
  if (!methods.count("opo") || !methods.count("orbit")) return s;

  // Per scene: the mean over its seeds where both methods finished (and, apart, where neither
  // run had a contact).
  for (const std::string& scene : scene_order) {
    EvalSceneResult sr, free;
    sr.scene = free.scene = scene;
    std::set<std::uint64_t> seeds;
    for (const EvalJob& j : jobs)
      if (j.scene == scene) seeds.insert(j.seed);
    for (std::uint64_t seed : seeds) {
      const auto a = by_id.find(EvalJob{scene, seed, "opo"}.id());
      const auto b = by_id.find(EvalJob{scene, seed, "orbit"}.id());
      if (a == by_id.end() || b == by_id.end() || !a->second->ok || !b->second->ok) continue;
      add_pair(a->second->metrics, b->second->metrics, &sr);
      if (a->second->metrics.at("contacts") == 0 && b->second->metrics.at("contacts") == 0)
        add_pair(a->second->metrics, b->second->metrics, &free);
    }
    if (sr.pairs == 0) continue;
    finish_scene(&sr);
    s.scenes.push_back(sr);
    if (free.pairs == 0) continue;
    finish_scene(&free);
    s.scenes_contact_free.push_back(free);
  }
  s.stats = paired_stats(s.scenes);
  s.stats_contact_free = paired_stats(s.scenes_contact_free);
  return s;
}

json::Json summary_json(const EvalSummary& s) {
  json::Json j;
  j["fidelity"] = s.fidelity;
  j["jobs"] = s.jobs;
  j["finished"] = s.finished;
  j["failed"] = s.failed;
  j["missing"] = s.missing;
  j["failures"] = json::Json::array();
  for (const EvalRunRecord& r : s.failures) j["failures"].push_back({{"run", r.job.id()}, {"reason", r.reason}});
  j["ok_runs"] = s.ok_runs;
  j["method_means"] = json::Json::object();
  for (const auto& [method, keys] : s.method_means) j["method_means"][method] = keys;
  j["paired"] = json::Json::array();
  for (const EvalPairedStat& st : s.stats)
    j["paired"].push_back({{"metric", st.metric.key},
                           {"label", st.metric.label},
                           {"better", st.metric.higher_is_better ? "higher" : "lower"},
                           {"scenes", st.scenes},
                           {"mean_ours", number_or_null(st.mean_ours)},
                           {"mean_orbit", number_or_null(st.mean_orbit)},
                           {"mean_diff", number_or_null(st.mean_diff)},
                           {"ci95", {number_or_null(st.ci_low), number_or_null(st.ci_high)}},
                           {"wins", st.wins},
                           {"ties", st.ties},
                           {"losses", st.losses},
                           {"win_rate", number_or_null(st.win_rate)}});
  j["paired_contact_free"] = json::Json::array();
  for (const EvalPairedStat& st : s.stats_contact_free)
    j["paired_contact_free"].push_back({{"metric", st.metric.key},
                                        {"scenes", st.scenes},
                                        {"mean_ours", number_or_null(st.mean_ours)},
                                        {"mean_orbit", number_or_null(st.mean_orbit)},
                                        {"mean_diff", number_or_null(st.mean_diff)},
                                        {"ci95", {number_or_null(st.ci_low), number_or_null(st.ci_high)}}});
  j["scenes"] = json::Json::array();
  for (const EvalSceneResult& sr : s.scenes)
    j["scenes"].push_back({{"scene", sr.scene}, {"pairs", sr.pairs}, {"ours", sr.ours}, {"orbit", sr.orbit}, {"diff", sr.diff}});
  j["fallback_causes"] = s.fallback_causes;
  j["plans"] = json::Json::object();
  for (const auto& [method, pc] : s.plans)
    j["plans"][method] = {{"plans", pc.plans}, {"complete", pc.complete}, {"infeasible_reported", pc.infeasible},
                          {"short_of_complete", pc.short_of_complete}, {"stopped_by_contact", pc.contacts}, {"replans", pc.replans}};
  j["runs_wall_time_s"] = s.wall_time_s;
  return j;
}

std::string summary_markdown(const EvalSummary& s, const std::string& command, const std::string& figure) {
  std::ostringstream os;
  os << "# opo eval: ours (opo) against orbiting\n\n";
  if (s.fidelity != "full")
    os << "**Fidelity: " << s.fidelity << ".** A reduced preset for fast iteration: do not report these figures.\n\n";
  else
    os << "Fidelity: full.\n\n";
  os << "```\n" << command << "\n```\n\n";
  os << s.jobs << " runs: " << s.finished - s.failed << " finished, " << s.failed << " failed, " << s.missing.size()
     << " not run. Scenes with a pair (both methods, same seed): " << s.scenes.size()
     << ". Summed run time: " << fixed(s.wall_time_s / 60.0, 1) << " min.\n\n";
  if (!s.stats.empty()) {
    os << "Each scene's value is the mean over its seeds; the difference is ours - orbiting, with a Student-t 95 % "
          "confidence interval over scenes. Win rate: the share of scenes where ours is better (ties count half), "
          "with wins / ties / losses.\n\n"
       << "| metric | better | ours | orbiting | ours - orbiting [95 % CI] | win rate (W/T/L) |\n"
       << "|---|---|---|---|---|---|\n";
    stats_rows(s.stats, os);
    os << "\n## Per scene: ours - orbiting\n\n| # | scene | pairs |";
    const std::size_t shown = 9;  // the nine headline metrics
    for (std::size_t i = 0; i < shown; ++i) os << " " << eval_metrics()[i].label << " |";
    os << "\n|---|---|---|";
    for (std::size_t i = 0; i < shown; ++i) os << "---|";
    os << "\n";
    int number = 0;
    for (const EvalSceneResult& sr : s.scenes) {
      os << "| " << ++number << " | " << sr.scene << " | " << sr.pairs << " |";
      for (std::size_t i = 0; i < shown; ++i) {
        const EvalMetric& m = eval_metrics()[i];
        os << " " << fixed(sr.diff.at(m.key), m.decimals, true) << " |";
      }
      os << "\n";
    }
    if (!figure.empty()) os << "\n![per-scene paired differences](" << figure << ")\n";
    // Path and motion time again over the pairs where both methods drove every plan to its end.
    std::vector<EvalPairedStat> whole_jobs;
    for (const EvalPairedStat& st : s.stats_contact_free)
      if (st.metric.key == "chassis_path_length_m" || st.metric.key == "motion_time_s" ||
          st.metric.key == "mean_size_iou")
        whole_jobs.push_back(st);
    if (!whole_jobs.empty() && whole_jobs[0].scenes > 0) {
      os << "\n## Pairs without a contact\n\nA plan the robot stops at a contact takes less path and time than "
            "one driven to its end. Over the scenes' pairs where neither run stopped a plan at a contact ("
         << whole_jobs[0].scenes << " of " << s.scenes.size() << " scenes):\n\n"
         << "| metric | better | ours | orbiting | ours - orbiting [95 % CI] | win rate (W/T/L) |\n"
         << "|---|---|---|---|---|---|\n";
      stats_rows(whole_jobs, os);
    }
  } else {
    os << "| metric |";
    for (const auto& [method, n] : s.ok_runs) os << " " << method << " (" << n << " runs) |";
    os << "\n|---|";
    for (std::size_t i = 0; i < s.ok_runs.size(); ++i) os << "---|";
    os << "\n";
    for (const EvalMetric& m : eval_metrics()) {
      os << "| " << m.label << " |";
      for (const auto& [method, n] : s.ok_runs) os << " " << fixed(s.method_means.at(method).at(m.key), m.decimals) << " |";
      os << "\n";
    }
  }
  if (!s.fallback_causes.empty()) {
    // Causes in the order of the first method's counts, largest first.
    std::map<std::string, int> total;
    for (const auto& [method, causes] : s.fallback_causes)
      for (const auto& [cause, n] : causes) total[cause] += n;
    std::vector<std::pair<int, std::string>> order;
    for (const auto& [cause, n] : total) order.push_back({-n, cause});
    std::sort(order.begin(), order.end());
    os << "\n## Tracking fallbacks by cause\n\nFallback frames summed over each method's finished runs "
          "(causes: docs/evaluation.md).\n\n| cause |";
    for (const auto& [method, n] : s.ok_runs) os << " " << method << " (" << n << " runs) |";
    os << "\n|---|";
    for (std::size_t i = 0; i < s.ok_runs.size(); ++i) os << "---|";
    os << "\n";
    for (const auto& [neg, cause] : order) {
      os << "| " << cause << " |";
      for (const auto& [method, n] : s.ok_runs) {
        const auto it = s.fallback_causes.find(method);
        const int v = it == s.fallback_causes.end() || !it->second.count(cause) ? 0 : it->second.at(cause);
        os << " " << v << " |";
      }
      os << "\n";
    }
  }
  if (!s.plans.empty()) {
    os << "\n## Observation plans\n\nEach plan by the planner's own verdict on the cluster box it was made for "
          "(complete: the observation phase frames the whole object in at least 95 % of its states), summed over "
          "each method's finished runs.\n\n| plans |";
    for (const auto& [method, pc] : s.plans) os << " " << method << " |";
    os << "\n|---|";
    for (std::size_t i = 0; i < s.plans.size(); ++i) os << "---|";
    os << "\n";
    auto row = [&](const char* label, int EvalRunRecord::PlanCounts::*field) {
      os << "| " << label << " |";
      for (const auto& [method, pc] : s.plans) {
        os << " " << pc.*field;
        if (field != &EvalRunRecord::PlanCounts::plans && pc.plans > 0) os << " (" << fixed(100.0 * (pc.*field) / pc.plans, 1) << " %)";
        os << " |";
      }
      os << "\n";
    };
    row("planned", &EvalRunRecord::PlanCounts::plans);
    row("complete", &EvalRunRecord::PlanCounts::complete);
    row("incomplete, infeasibility reported", &EvalRunRecord::PlanCounts::infeasible);
    row("incomplete, optimiser short of complete (or baseline)", &EvalRunRecord::PlanCounts::short_of_complete);
    row("stopped by a contact", &EvalRunRecord::PlanCounts::contacts);
    row("replans (stopped to plan again)", &EvalRunRecord::PlanCounts::replans);
  }
  if (!s.failures.empty()) {
    os << "\n## Failed runs\n\n| run | reason |\n|---|---|\n";
    for (const EvalRunRecord& r : s.failures) {
      std::string reason;  // a table cell: no pipes, no line breaks
      for (char c : r.reason) reason += c == '|' ? std::string("\\|") : c == '\n' ? std::string(" ") : std::string(1, c);
      os << "| " << r.job.id() << " | " << reason << " |\n";
    }
  }
  if (!s.missing.empty()) {
    os << "\n## Not run\n\n";
    for (const std::string& id : s.missing) os << "- " << id << "\n";
  }
  return os.str();
}

EvalComparison compare_batches(const std::vector<EvalRunRecord>& before, const std::vector<EvalRunRecord>& after,
                               const std::string& method) {
  EvalComparison c;
  c.method = method;
  std::map<std::string, const EvalRunRecord*> by_id;
  for (const EvalRunRecord& r : before)
    if (r.ok && r.job.method == method) by_id[r.job.id()] = &r;
  std::vector<std::string> scene_order;
  std::map<std::string, EvalSceneResult> by_scene;
  for (const EvalRunRecord& a : after) {
    if (!a.ok || a.job.method != method) continue;
    const auto b = by_id.find(a.job.id());
    if (b == by_id.end()) continue;
    if (!by_scene.count(a.job.scene)) scene_order.push_back(a.job.scene);
    EvalSceneResult& sr = by_scene[a.job.scene];
    sr.scene = a.job.scene;
    add_pair(a.metrics, b->second->metrics, &sr);
    ++c.pairs;
  }
  for (const std::string& scene : scene_order) {
    EvalSceneResult sr = by_scene.at(scene);
    finish_scene(&sr);
    c.scenes.push_back(sr);
  }
  c.stats = paired_stats(c.scenes);
  return c;
}

std::string comparison_markdown(const EvalComparison& c, const std::string& command) {
  std::ostringstream os;
  os << "# opo eval compare: " << c.method << ", after - before\n\n```\n" << command << "\n```\n\n"
     << c.pairs << " runs of " << c.method << " finished in both batches (same scene and seed), over " << c.scenes.size()
     << " scenes. Each scene's value is the mean over its seeds; the difference is after - before, with a Student-t 95 % "
        "confidence interval over scenes. Win rate: the share of scenes where after is better (ties count half).\n\n"
     << "| metric | better | after | before | after - before [95 % CI] | win rate (W/T/L) |\n"
     << "|---|---|---|---|---|---|\n";
  stats_rows(c.stats, os);
  return os.str();
}

}  // namespace opo
