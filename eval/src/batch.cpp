#include "opo/eval/batch.h"

#include <cctype>
#include <set>

namespace opo {
namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

// A non-negative decimal integer of at most 18 digits (no sign, no spaces inside).
bool parse_uint(const std::string& s, std::uint64_t* v) {
  if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos) return false;
  *v = std::stoull(s);
  return true;
}

// "A" or "A-B" with A <= B; at most 100 000 values.
Status parse_range(const std::string& item, const std::string& flag, std::vector<std::uint64_t>* out) {
  const auto dash = item.find('-');
  std::uint64_t a = 0, b = 0;
  const bool ok = dash == std::string::npos ? parse_uint(item, &a) && parse_uint(item, &b)
                                            : parse_uint(item.substr(0, dash), &a) && parse_uint(item.substr(dash + 1), &b);
  if (!ok || b < a)
    return Status::invalid_argument(flag + ": expected N or A-B with 0 <= A <= B, got '" + item + "'");
  if (b - a >= 100000) return Status::invalid_argument(flag + ": the range '" + item + "' has more than 100000 values");
  for (std::uint64_t v = a; v <= b; ++v) out->push_back(v);
  return Status::ok();
}

}  // namespace

std::string EvalJob::id() const {
  // A scene file is named by its file name without the extension.
  std::string name = scene;
  if (const auto slash = name.find_last_of('/'); slash != std::string::npos) name = name.substr(slash + 1);
  for (const char* ext : {".yaml", ".yml"}) {
    const std::string e = ext;
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) name.resize(name.size() - e.size());
  }
  std::string s;
  for (char c : name) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-') ? c : '-';
  return s + "_seed" + std::to_string(seed) + "_" + method;
}

Result<std::vector<EvalSceneSpec>> parse_scene_list(const std::string& text, const std::string& flag) {
  std::vector<EvalSceneSpec> out;
  std::set<std::string> seen;
  const std::string prefix = "generated:";
  for (const std::string& raw : split(text, ',')) {
    std::string item = trim(raw);
    std::vector<std::uint64_t> seeds;
    if (const auto at = item.rfind('@'); at != std::string::npos) {
      const std::string spec = item.substr(at + 1);
      item = item.substr(0, at);
      // Seeds after '@' use '+' between ranges, since ',' separates scenes: bedroom@1-3+7.
      for (const std::string& r : split(spec, '+'))
        if (Status s = parse_range(trim(r), flag + " " + raw + " (SCENE@SEEDS)", &seeds); !s) return s;
    }
    if (item.empty()) return Status::invalid_argument(flag + ": empty entry in '" + text + "'");
    std::vector<std::string> expanded;
    if (item.rfind(prefix, 0) == 0) {
      std::vector<std::uint64_t> gen;
      if (Status s = parse_range(item.substr(prefix.size()), flag + " " + item, &gen); !s) return s;
      for (std::uint64_t n : gen) expanded.push_back(prefix + std::to_string(n));
    } else {
      expanded.push_back(item);
    }
    for (const std::string& e : expanded) {
      if (!seen.insert(e).second) return Status::invalid_argument(flag + ": scene '" + e + "' is listed twice");
      out.push_back({e, seeds});
    }
  }
  return out;
}

Result<std::vector<std::uint64_t>> parse_seed_list(const std::string& text, const std::string& flag) {
  std::vector<std::uint64_t> out;
  for (const std::string& raw : split(text, ','))
    if (Status s = parse_range(trim(raw), flag, &out); !s) return s;
  std::set<std::uint64_t> seen;
  for (std::uint64_t v : out)
    if (!seen.insert(v).second) return Status::invalid_argument(flag + ": seed " + std::to_string(v) + " is listed twice");
  return out;
}

Result<std::vector<std::string>> parse_method_list(const std::string& text, const std::string& flag) {
  std::vector<std::string> out;
  for (const std::string& raw : split(text, ',')) {
    const std::string m = trim(raw);
    if (m != "opo" && m != "orbit") return Status::invalid_argument(flag + ": expected opo or orbit, got '" + m + "'");
    for (const std::string& o : out)
      if (o == m) return Status::invalid_argument(flag + ": method '" + m + "' is listed twice");
    out.push_back(m);
  }
  return out;
}

Result<std::vector<EvalJob>> make_jobs(const std::vector<EvalSceneSpec>& scenes, const std::vector<std::uint64_t>& seeds,
                                       const std::vector<std::string>& methods) {
  std::vector<EvalJob> jobs;
  std::set<std::string> ids;
  for (const EvalSceneSpec& sc : scenes)
    for (std::uint64_t seed : sc.seeds.empty() ? seeds : sc.seeds)
      for (const std::string& m : methods) {
        EvalJob j{sc.scene, seed, m};
        if (!ids.insert(j.id()).second)
          return Status::invalid_argument("--scenes: two scenes share the run folder name '" + j.id() +
                                          "' (only [A-Za-z0-9._-] is kept); rename one");
        jobs.push_back(j);
      }
  return jobs;
}

Result<Shard> parse_shard(const std::string& text, const std::string& flag) {
  const auto slash = text.find('/');
  std::uint64_t k = 0, n = 0;
  if (slash == std::string::npos || !parse_uint(text.substr(0, slash), &k) || !parse_uint(text.substr(slash + 1), &n) ||
      n < 1 || k < 1 || k > n || n > 100000)
    return Status::invalid_argument(flag + ": expected K/N with 1 <= K <= N, got '" + text + "'");
  return Shard{static_cast<int>(k), static_cast<int>(n)};
}

std::vector<EvalJob> shard_jobs(const std::vector<EvalJob>& jobs, const Shard& shard) {
  std::vector<EvalJob> out;
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(shard.count)) == shard.index - 1) out.push_back(jobs[i]);
  return out;
}

}  // namespace opo
