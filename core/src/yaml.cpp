#include "opo/core/yaml.h"

#include <cmath>
#include <map>
#include <sstream>

namespace opo::yaml {

Reader Reader::parse(const std::string& text, const std::string& file) {
  try {
    return Reader(YAML::Load(text), file);
  } catch (const YAML::ParserException& e) {
    std::ostringstream os;
    os << file << ":" << e.mark.line + 1 << ":" << e.mark.column + 1 << ": YAML syntax error: "
       << e.msg;
    throw ConfigError(os.str());
  }
}

bool Reader::has(const std::string& key) const { return node_.IsMap() && node_[key]; }

std::string Reader::where() const {
  std::ostringstream os;
  os << file_;
  const YAML::Mark m = node_.Mark();
  if (!m.is_null()) os << ":" << m.line + 1 << ":" << m.column + 1;
  os << ": " << (path_.empty() ? std::string("(top level)") : path_);
  return os.str();
}

void Reader::fail(const std::string& what) const { throw ConfigError(where() + ": " + what); }

void Reader::expect_map(std::initializer_list<const char*> allowed) const {
  expect_keys(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void Reader::expect_keys(const std::vector<std::string>& allowed) const {
  if (!node_.IsMap()) fail("expected a mapping of keys");
  std::map<std::string, YAML::Mark> seen;  // a repeated key would be read as its first value
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (const auto [it, fresh] = seen.emplace(key, kv.first.Mark()); !fresh) {
      Reader(kv.first, file_, path_.empty() ? key : path_ + "." + key)
          .fail("duplicate key '" + key + "' (first at line " + std::to_string(it->second.line + 1) + ")");
    }
    bool ok = false;
    for (const std::string& a : allowed) ok = ok || key == a;
    if (!ok) {
      std::ostringstream os;
      os << "unknown key '" << key << "' (allowed:";
      for (const std::string& a : allowed) os << " " << a;
      os << ")";
      Reader(kv.first, file_, path_.empty() ? key : path_ + "." + key).fail(os.str());
    }
  }
}

void Reader::expect_sequence(std::size_t min_size) const {
  if (!node_.IsSequence()) fail("expected a list");
  if (node_.size() < min_size) {
    fail("expected at least " + std::to_string(min_size) + " entries, got " +
         std::to_string(node_.size()));
  }
}

Reader Reader::child(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping with key '" + key + "'");
  const YAML::Node c = node_[key];
  if (!c) fail("missing required key '" + key + "'");
  return Reader(c, file_, path_.empty() ? key : path_ + "." + key);
}

Reader Reader::at(std::size_t i) const {
  if (!node_.IsSequence() || i >= node_.size()) fail("no element " + std::to_string(i));
  return Reader(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
}

double Reader::as_double() const {
  if (!node_.IsScalar()) fail("expected a number");
  double v = 0.0;
  try {
    v = node_.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number, got '" + node_.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail("expected a finite number, got '" + node_.Scalar() + "'");
  return v;
}

int Reader::as_int() const {
  if (!node_.IsScalar()) fail("expected an integer");
  try {
    return node_.as<int>();
  } catch (const YAML::Exception&) {
    fail("expected an integer, got '" + node_.Scalar() + "'");
  }
}

bool Reader::as_bool() const {
  if (!node_.IsScalar()) fail("expected true or false");
  try {
    return node_.as<bool>();
  } catch (const YAML::Exception&) {
    fail("expected true or false, got '" + node_.Scalar() + "'");
  }
}

std::string Reader::as_string() const {
  if (!node_.IsScalar()) fail("expected a string");
  return node_.Scalar();
}

std::vector<double> Reader::as_doubles(int expected_count) const {
  if (!node_.IsSequence()) {
    fail(expected_count >= 0 ? "expected a list of " + std::to_string(expected_count) + " numbers"
                             : "expected a list of numbers");
  }
  if (expected_count >= 0 && static_cast<int>(node_.size()) != expected_count) {
    fail("expected " + std::to_string(expected_count) + " numbers, got " +
         std::to_string(node_.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(at(i).as_double());
  return out;
}

Eigen::Vector3d Reader::as_vector3() const {
  const auto v = as_doubles(3);
  return {v[0], v[1], v[2]};
}

double Reader::get_double(const std::string& key, double fallback) const {
  return has(key) ? child(key).as_double() : fallback;
}
int Reader::get_int(const std::string& key, int fallback) const {
  return has(key) ? child(key).as_int() : fallback;
}
bool Reader::get_bool(const std::string& key, bool fallback) const {
  return has(key) ? child(key).as_bool() : fallback;
}
std::string Reader::get_string(const std::string& key, const std::string& fallback) const {
  return has(key) ? child(key).as_string() : fallback;
}

}  // namespace opo::yaml
