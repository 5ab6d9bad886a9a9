// opo eval: every (scene, seed, method) of a batch as an independent simulator run, resumable and
// shardable, then the paired comparison over scenes (docs/evaluation.md). opo eval merge
// combines the folders of shards run apart; opo eval compare judges a change between two batches.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <mutex>
#include <ostream>
#include <sstream>
#include <thread>

#include "commands.h"
#include "eval_figure.h"
#include "opo/apps/cli.h"
#include "opo/core/io.h"
#include "opo/core/json.h"
#include "opo/core/log.h"
#include "opo/eval/batch.h"
#include "opo/eval/batch_summary.h"
#include "sim_job.h"

namespace opo::apps {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* const kPartialPrefix = ".partial-";

struct EvalOptions {
  std::string scenes, seeds = "1", methods = "opo,orbit", out, config, fidelity = "full", shard;
  int jobs = 0;  // 0: one per core
  bool retry_failed = false;
  std::vector<std::string> merge_inputs;
  std::string merge_out;
  std::string compare_before, compare_after, compare_method = "opo", compare_out;
};

// The batch folder's manifest: the whole (unsharded) job list, what produced it, and the config.
struct Manifest {
  std::vector<EvalJob> jobs;
  std::string fidelity, command;
  std::string config_yaml;  // config_used.yaml beside batch.json
};

std::string duration_text(double s) {
  const long t = std::lround(std::max(0.0, s));
  std::ostringstream os;
  if (t >= 3600) os << t / 3600 << "h" << std::setw(2) << std::setfill('0') << (t % 3600) / 60 << "m";
  else os << t / 60 << "m" << std::setw(2) << std::setfill('0') << t % 60 << "s";
  return os.str();
}

json::Json manifest_json(const Manifest& m) {
  json::Json jobs = json::Json::array();
  for (const EvalJob& j : m.jobs) jobs.push_back({{"scene", j.scene}, {"seed", j.seed}, {"method", j.method}});
  return {{"opo_version", kOpoVersion}, {"fidelity", m.fidelity}, {"command", m.command}, {"jobs", jobs}};
}

Result<Manifest> load_manifest(const fs::path& dir) {
  const fs::path file = dir / "batch.json";
  auto j = json::load_file(file.string());
  if (!j) return Status::invalid_argument(dir.string() + " is not a batch folder: " + j.status().message());
  Manifest m;
  const json::Json& js = *j;
  if (!js.contains("jobs") || !js["jobs"].is_array() || !js.contains("fidelity") || !js["fidelity"].is_string())
    return Status::parse_error(file.string() + ": expected jobs (array) and fidelity");
  m.fidelity = js["fidelity"].get<std::string>();
  if (js.contains("command") && js["command"].is_string()) m.command = js["command"].get<std::string>();
  for (const json::Json& e : js["jobs"]) {
    if (!e.is_object() || !e.contains("scene") || !e["scene"].is_string() || !e.contains("seed") ||
        !e["seed"].is_number_unsigned() || !e.contains("method") || !e["method"].is_string())
      return Status::parse_error(file.string() + ": jobs: expected {scene, seed, method} entries");
    m.jobs.push_back({e["scene"].get<std::string>(), e["seed"].get<std::uint64_t>(), e["method"].get<std::string>()});
  }
  std::error_code ec;
  if (!fs::is_regular_file(dir / "config_used.yaml", ec))
    return Status::parse_error(dir.string() + ": batch.json without config_used.yaml");
  auto config = read_text_file((dir / "config_used.yaml").string());
  if (!config) return config.status();
  m.config_yaml = *config;
  return m;
}

bool same_jobs(const std::vector<EvalJob>& a, const std::vector<EvalJob>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].id() != b[i].id()) return false;
  return true;
}

// `dir` holds `m`'s batch, or nothing yet (then the manifest is written). Another batch there
// is a usage error: a resumed batch must be the same batch.
Status claim_batch_folder(const fs::path& dir, const Manifest& m) {
  std::error_code ec;
  if (fs::exists(dir / "batch.json", ec)) {
    auto old = load_manifest(dir);
    if (!old) return old.status();
    if (!same_jobs(old->jobs, m.jobs))
      return Status::invalid_argument("--out " + dir.string() +
                                      " holds another batch (its scenes, seeds or methods differ): choose a new folder");
    if (old->config_yaml != m.config_yaml)
      return Status::invalid_argument("--out " + dir.string() + " holds a batch run with another configuration (" +
                                      (dir / "config_used.yaml").string() + "): choose a new folder");
    return Status::ok();
  }
  if (Status s = ensure_output_directory(dir.string()); !s) return s;
  fs::create_directories(dir / "runs", ec);
  if (ec) return Status::io_error("cannot create '" + (dir / "runs").string() + "': " + ec.message());
  if (Status s = write_file_atomic((dir / "config_used.yaml").string(), m.config_yaml); !s) return s;
  return write_file_atomic((dir / "batch.json").string(), json::dump(manifest_json(m)));
}

// A finished run's record, or nullopt when the folder holds none (or an unreadable one).
std::optional<EvalRunRecord> read_run(const fs::path& run_dir) {
  std::error_code ec;
  if (!fs::is_regular_file(run_dir / "run.json", ec)) return std::nullopt;
  auto run = json::load_file((run_dir / "run.json").string());
  if (!run) return std::nullopt;
  std::optional<json::Json> metrics;
  if (fs::is_regular_file(run_dir / "metrics.json", ec)) {
    auto m = json::load_file((run_dir / "metrics.json").string());
    if (!m) return std::nullopt;
    metrics = *m;
  }
  auto r = parse_run_record(*run, metrics ? &*metrics : nullptr, (run_dir / "run.json").string());
  if (!r) return std::nullopt;
  return *r;
}

// Runs one job into runs/.partial-<id>, then renames it to runs/<id>: a folder named by a job id
// is always a finished run (run.json written last).
EvalRunRecord run_job(const EvalJob& job, const SimConfig& base, const fs::path& runs_dir) {
  EvalRunRecord rec;
  rec.job = job;
  const auto t0 = Clock::now();
  const fs::path partial = runs_dir / (kPartialPrefix + job.id());
  const fs::path final_dir = runs_dir / job.id();
  std::error_code ec;
  fs::remove_all(partial, ec);
  fs::create_directories(partial, ec);
  Status st;
  if (ec) st = Status::io_error("cannot create '" + partial.string() + "': " + ec.message());
  if (st) {
    try {
      st = [&]() -> Status {
        auto scene = load_sim_scene(job.scene, "--scenes");
        if (!scene) return scene.status();
        const SimConfig cfg = sim_config_for(base, job.method == "orbit" ? PlanMethod::kOrbit : PlanMethod::kOpo, job.seed);
        auto run = run_closed_loop(*scene, cfg);
        if (!run) return run.status();
        const SimMetrics m = compute_sim_metrics(*scene, *run);
        if (Status s = write_sim_run(*scene, *run, m, config_used_yaml(cfg, "opo eval", scene->name), partial); !s) return s;
        const json::Json metrics = sim_metrics_json(m, *run);
        auto parsed = parse_run_record({{"scene", job.scene}, {"seed", job.seed}, {"method", job.method}, {"status", "ok"}},
                                       &metrics, job.id());
        if (!parsed) return parsed.status();
        rec.metrics = parsed->metrics;
        return Status::ok();
      }();
    } catch (const std::exception& e) {
      st = Status::internal(std::string("internal error: ") + e.what());
    }
  }
  rec.ok = st.is_ok();
  rec.reason = st.message();
  rec.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!rec.ok) {  // a failed run keeps only its record
    fs::remove_all(partial, ec);
    fs::create_directories(partial, ec);
    rec.metrics.clear();
  }
  Status w = write_file_atomic((partial / "run.json").string(), json::dump(run_record_json(rec)));
  if (w) {
    fs::remove_all(final_dir, ec);  // a failed run being retried
    fs::rename(partial, final_dir, ec);
    if (ec) w = Status::io_error("cannot rename '" + partial.string() + "' to '" + final_dir.string() + "': " + ec.message());
  }
  if (!w) {  // not even the record could be written: the job stays unfinished
    fs::remove_all(partial, ec);
    rec.ok = false;
    rec.reason = w.message();
  }
  return rec;
}

// summary.json, summary.md and summary.png of the records found for `m`'s jobs in `dir`.
Result<EvalSummary> write_summary(const fs::path& dir, const Manifest& m, const std::vector<EvalJob>& jobs) {
  std::vector<EvalRunRecord> records;
  for (const EvalJob& j : jobs)
    if (auto r = read_run(dir / "runs" / j.id())) records.push_back(*r);
  EvalSummary s = summarize_batch(jobs, records, m.fidelity);
  const std::string title = "opo eval: ours - orbiting per scene" + fidelity_title_suffix(m.fidelity);
  const std::vector<unsigned char> png = render_eval_png(s, title);
  for (Status st : {write_file_atomic((dir / "summary.json").string(), json::dump(summary_json(s))),
                    write_file_atomic((dir / "summary.md").string(), summary_markdown(s, m.command, "summary.png")),
                    write_file_atomic((dir / "summary.png").string(), std::string(png.begin(), png.end()))})
    if (!st) return st;
  return s;
}

std::string fixed(double v, int decimals, bool sign = false) { return format_value(v, decimals, sign, "n/a"); }

void print_summary(std::ostream& out, const fs::path& dir, const EvalSummary& s) {
  if (s.fidelity != "full") out << "FIDELITY " << s.fidelity << " (reduced preset, for iteration only)\n";
  out << s.jobs << " runs: " << s.finished - s.failed << " finished, " << s.failed << " failed, " << s.missing.size()
      << " not run; " << s.scenes.size() << " scenes with pairs\n";
  if (!s.scenes.empty()) {
    out << "metric                       ours       orbit      ours - orbiting [95 % CI]       win rate\n";
    for (const EvalPairedStat& st : s.stats) {
      const int d = st.metric.decimals;
      std::ostringstream diff;
      diff << fixed(st.mean_diff, d, true) << " [" << fixed(st.ci_low, d, true) << ", " << fixed(st.ci_high, d, true) << "]";
      out << "  " << std::left << std::setw(27) << st.metric.label.substr(0, 26) << std::setw(11) << fixed(st.mean_ours, d)
          << std::setw(11) << fixed(st.mean_orbit, d) << std::setw(32) << diff.str() << fixed(st.win_rate, 2) << "\n"
          << std::right;
    }
  }
  out << "wrote " << (dir / "summary.md").string() << ", summary.json, summary.png and runs/<run>/\n";
}

std::string eval_command_line(const EvalOptions& o) {
  std::string c = "opo eval --scenes " + o.scenes + " --seeds " + o.seeds + " --methods " + o.methods;
  if (o.fidelity != "full") c += " --fidelity " + o.fidelity;
  if (!o.config.empty()) c += " --config " + o.config;
  if (!o.shard.empty()) c += " --shard " + o.shard;
  return c + " --jobs " + std::to_string(o.jobs) + " --out " + o.out;
}

int run_eval(const EvalOptions& o, std::ostream& out, std::ostream& err) {
  const std::string cmd = "eval";
  auto scenes = parse_scene_list(o.scenes, "--scenes");
  if (!scenes) return report_error(err, cmd, scenes.status());
  auto seeds = parse_seed_list(o.seeds, "--seeds");
  if (!seeds) return report_error(err, cmd, seeds.status());
  auto methods = parse_method_list(o.methods, "--methods");
  if (!methods) return report_error(err, cmd, methods.status());
  auto all_jobs = make_jobs(*scenes, *seeds, *methods);
  if (!all_jobs) return report_error(err, cmd, all_jobs.status());
  Shard shard;
  if (!o.shard.empty()) {
    auto sh = parse_shard(o.shard, "--shard");
    if (!sh) return report_error(err, cmd, sh.status());
    shard = *sh;
  }
  const std::vector<EvalJob> jobs = shard_jobs(*all_jobs, shard);
  // Every scene must load before anything runs: a typo fails now, not an hour in.
  for (const EvalSceneSpec& sc : *scenes) {
    auto scene = load_sim_scene(sc.scene, "--scenes");
    if (!scene) return report_error(err, cmd, scene.status());
  }
  auto loaded = load_sim_config(o.fidelity == "quick", o.config);
  if (!loaded) return report_error(err, cmd, loaded.status());
  const SimConfig base = *loaded;

  Manifest m;
  m.jobs = *all_jobs;
  m.fidelity = sim_fidelity_name(base.sim.fidelity);
  const int n_threads = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  EvalOptions shown = o;
  shown.jobs = n_threads;
  m.command = eval_command_line(shown);
  m.config_yaml = config_used_yaml(base, "opo eval", "per run: see runs/<run>/config_used.yaml");
  const fs::path dir = o.out;
  if (Status s = claim_batch_folder(dir, m); !s) return report_error(err, cmd, s);
  const fs::path runs_dir = dir / "runs";

  // What is left: jobs without a finished record (failed ones too with --retry-failed).
  std::vector<EvalJob> todo;
  int done_before = 0;
  for (const EvalJob& j : jobs) {
    std::error_code ec;
    fs::remove_all(runs_dir / (kPartialPrefix + j.id()), ec);  // a killed run's leftovers
    const auto r = read_run(runs_dir / j.id());
    if (r && (r->ok || !o.retry_failed)) {
      ++done_before;
      continue;
    }
    if (!r && fs::exists(runs_dir / j.id(), ec)) {
      log::warn("opo eval: " + (runs_dir / j.id()).string() + " holds no readable run record; running it again");
      fs::remove_all(runs_dir / j.id(), ec);
    }
    todo.push_back(j);
  }
  err << "opo eval: " << jobs.size() << " runs" << (o.shard.empty() ? "" : " in shard " + o.shard) << ", "
      << done_before << " already finished, " << todo.size() << " to run on " << n_threads << " thread"
      << (n_threads > 1 ? "s" : "") << (m.fidelity != "full" ? " (FIDELITY " + m.fidelity + ")" : "") << "\n";

  std::mutex mu;
  std::atomic<std::size_t> next{0};
  int finished_now = 0, failed_now = 0;
  const auto t0 = Clock::now();
  auto worker = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size()) return;
      const EvalRunRecord r = run_job(todo[i], base, runs_dir);
      std::lock_guard<std::mutex> lock(mu);
      ++finished_now;
      failed_now += !r.ok;
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const std::size_t left = todo.size() - static_cast<std::size_t>(finished_now);
      err << "opo eval: [" << done_before + finished_now << "/" << jobs.size() << "] " << r.job.scene << " seed "
          << r.job.seed << " " << r.job.method << ": " << (r.ok ? "ok" : "FAILED (" + r.reason + ")") << " in "
          << duration_text(r.wall_time_s) << "; " << left << " left, elapsed " << duration_text(elapsed);
      if (left > 0) err << ", ETA " << duration_text(elapsed / finished_now * static_cast<double>(left));
      err << "\n";
      err.flush();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min<int>(n_threads, static_cast<int>(todo.size())); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  auto summary = write_summary(dir, m, jobs);
  if (!summary) return report_error(err, cmd, summary.status());
  print_summary(out, dir, *summary);
  if (summary->failed > 0 || !summary->missing.empty()) {
    err << "opo eval: " << summary->failed << " runs failed, " << summary->missing.size()
        << " not run (reasons in " << (dir / "summary.md").string() << ")\n";
    return kExitFailure;
  }
  return kExitOk;
}

Status copy_run(const fs::path& from, const fs::path& runs_dir, const std::string& id) {
  const fs::path partial = runs_dir / (kPartialPrefix + id);
  std::error_code ec;
  fs::remove_all(partial, ec);
  fs::copy(from, partial, fs::copy_options::recursive, ec);
  if (!ec) {
    fs::remove_all(runs_dir / id, ec);
    fs::rename(partial, runs_dir / id, ec);
  }
  if (ec) {
    fs::remove_all(partial, ec);
    return Status::io_error("cannot copy '" + from.string() + "' into '" + runs_dir.string() + "': " + ec.message());
  }
  return Status::ok();
}

int run_merge(const EvalOptions& o, std::ostream& out, std::ostream& err) {
  const std::string cmd = "eval merge";
  if (o.merge_inputs.empty()) return report_error(err, cmd, Status::invalid_argument("expected one or more batch folders"));
  std::vector<Manifest> inputs;
  for (const std::string& in : o.merge_inputs) {
    auto mf = load_manifest(in);
    if (!mf) return report_error(err, cmd, mf.status());
    if (!inputs.empty()) {
      if (!same_jobs(mf->jobs, inputs.front().jobs))
        return report_error(err, cmd, Status::invalid_argument(in + " is a different batch than " + o.merge_inputs.front() +
                                                               " (its scenes, seeds or methods differ)"));
      if (mf->config_yaml != inputs.front().config_yaml)
        return report_error(err, cmd, Status::invalid_argument(in + " ran with another configuration than " +
                                                               o.merge_inputs.front() + " (config_used.yaml differs)"));
    }
    inputs.push_back(*mf);
  }
  Manifest m = inputs.front();
  m.command = "opo eval merge";
  for (const std::string& in : o.merge_inputs) m.command += " " + in;
  m.command += " --out " + o.merge_out;
  const fs::path dir = o.merge_out;
  if (Status s = claim_batch_folder(dir, m); !s) return report_error(err, cmd, s);
  int copied = 0;
  for (const EvalJob& j : m.jobs) {
    const auto have = read_run(dir / "runs" / j.id());
    if (have && have->ok) continue;
    std::optional<fs::path> best;  // an ok run over a failed one; the first input wins a tie
    bool best_ok = false;
    for (const std::string& in : o.merge_inputs) {
      const fs::path p = fs::path(in) / "runs" / j.id();
      std::error_code ec;
      if (fs::equivalent(fs::path(in), dir, ec)) continue;
      const auto r = read_run(p);
      if (r && (!best || (r->ok && !best_ok))) {
        best = p;
        best_ok = r->ok;
      }
    }
    if (!best || (have && !best_ok)) continue;
    if (Status s = copy_run(*best, dir / "runs", j.id()); !s) return report_error(err, cmd, s);
    ++copied;
  }
  err << "opo eval merge: " << copied << " runs copied into " << (dir / "runs").string() << "\n";
  auto summary = write_summary(dir, m, m.jobs);
  if (!summary) return report_error(err, cmd, summary.status());
  print_summary(out, dir, *summary);
  return kExitOk;
}

// Every finished run in a batch folder's runs/.
std::vector<EvalRunRecord> read_runs(const fs::path& dir) {
  std::vector<EvalRunRecord> out;
  std::error_code ec;
  std::vector<fs::path> run_dirs;
  for (const auto& e : fs::directory_iterator(dir / "runs", ec))
    if (e.is_directory(ec) && e.path().filename().string().rfind(kPartialPrefix, 0) != 0) run_dirs.push_back(e.path());
  std::sort(run_dirs.begin(), run_dirs.end());
  for (const fs::path& p : run_dirs)
    if (auto r = read_run(p)) out.push_back(*r);
  return out;
}

int run_compare(const EvalOptions& o, std::ostream& out, std::ostream& err) {
  const std::string cmd = "eval compare";
  auto before = load_manifest(o.compare_before);
  if (!before) return report_error(err, cmd, before.status());
  auto after = load_manifest(o.compare_after);
  if (!after) return report_error(err, cmd, after.status());
  if (before->fidelity != after->fidelity)
    return report_error(err, cmd, Status::invalid_argument("the batches ran at different fidelities (" + o.compare_before + ": " +
                                                           before->fidelity + ", " + o.compare_after + ": " +
                                                           after->fidelity + "); compare like with like"));
  const EvalComparison c = compare_batches(read_runs(o.compare_before), read_runs(o.compare_after), o.compare_method);
  if (c.pairs == 0)
    return report_error(err, cmd, Status::invalid_argument("no run of " + o.compare_method + " finished in both " +
                                                           o.compare_before + " and " + o.compare_after +
                                                           " with the same scene and seed"));
  std::string command = "opo eval compare " + o.compare_before + " " + o.compare_after + " --method " + o.compare_method;
  if (!o.compare_out.empty()) command += " --out " + o.compare_out;
  std::string md = comparison_markdown(c, command);
  if (before->config_yaml != after->config_yaml) md += "\nThe batches' config_used.yaml differ.\n";
  if (!o.compare_out.empty()) {
    if (Status s = write_file_atomic(o.compare_out, md); !s) return report_error(err, cmd, s);
    err << "opo eval compare: wrote " << o.compare_out << "\n";
  }
  out << md;
  return kExitOk;
}

}  // namespace

Command make_eval_command() {
  auto o = std::make_shared<EvalOptions>();
  auto merge = std::make_shared<CLI::App*>(nullptr);
  auto compare = std::make_shared<CLI::App*>(nullptr);
  Command c;
  c.setup = [o, merge, compare](CLI::App& app) {
    CLI::App* sub = app.add_subcommand(
        "eval", "Batch evaluation: every (scene, seed, method) as its own simulator run, then the paired comparison "
                "ours - orbiting over scenes (docs/evaluation.md)");
    sub->add_option("--scenes", o->scenes,
                    "comma-separated scenes: bundled names, scene files, generated:N or generated:A-B, each "
                    "optionally with its own seeds after @ (e.g. bedroom@1-3,living_room@1-3,suv@1-3,generated:1-20)");
    sub->add_option("--seeds", o->seeds, "seeds of the sensor noise and odometry drift: N, A-B, comma-separated (default 1)");
    sub->add_option("--methods", o->methods, "opo, orbit or opo,orbit (default)");
    sub->add_option("--jobs", o->jobs, "runs at a time, one thread each (default: one per core)")->check(CLI::Range(1, 256));
    sub->add_option("--out", o->out, "batch folder: batch.json, runs/<run>/, summary.{md,json,png}; rerunning resumes it");
    sub->add_option("--config", o->config, "config YAML over the simulator's preset, as for opo sim");
    sub->add_option("--fidelity", o->fidelity, "full (default) or quick (config/sim_quick.yaml: fast iteration, labelled)")
        ->check(CLI::IsMember({"full", "quick"}));
    sub->add_option("--shard", o->shard, "K/N: run only every N-th job from the K-th (1-based); merge with opo eval merge");
    sub->add_flag("--retry-failed", o->retry_failed, "run the batch's failed runs again (finished ones are kept)");
    sub->require_subcommand(0, 1);
    CLI::App* m = sub->add_subcommand("merge", "Combine batch folders (shards of one batch) into one and summarise it");
    m->add_option("inputs", o->merge_inputs, "batch folders of the same batch (same jobs and config)")->required();
    m->add_option("--out", o->merge_out, "the merged batch folder")->required();
    *merge = m;
    CLI::App* cmp = sub->add_subcommand(
        "compare", "One method's change between two batches (same scenes and seeds): after - before per metric, with "
                   "95 % CIs over scenes");
    cmp->add_option("before", o->compare_before, "batch folder before the change")->required();
    cmp->add_option("after", o->compare_after, "batch folder after the change")->required();
    cmp->add_option("--method", o->compare_method, "the method compared (default opo)")->check(CLI::IsMember({"opo", "orbit"}));
    cmp->add_option("--out", o->compare_out, "also write the table to this Markdown file");
    *compare = cmp;
    return sub;
  };
  c.run = [o, merge, compare](std::ostream& out, std::ostream& err) {
    if (*merge && (*merge)->parsed()) return run_merge(*o, out, err);
    if (*compare && (*compare)->parsed()) return run_compare(*o, out, err);
    if (o->scenes.empty() || o->out.empty()) {
      err << "opo eval: --scenes and --out are required (or: opo eval merge DIR... --out DIR)\n";
      return kExitUsage;
    }
    return run_eval(*o, out, err);
  };
  return c;
}

}  // namespace opo::apps
