// YAML reading helpers (an adapter header: it exposes yaml-cpp on purpose, include it only from
// config loaders). Every error names the file, the line and the key path:
//   "robot.yaml:14:9: arm.dh[2].a: expected a number, got 'abc'".
// Loaders call these inside a try block, catch yaml::ConfigError and return a Status.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

namespace opo::yaml {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A node plus where it came from: the file name and its key path ("arm.dh[2]").
class Reader {
 public:
  Reader(YAML::Node node, std::string file, std::string path = "")
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

  // Parses text; throws ConfigError with file and line on a syntax error.
  static Reader parse(const std::string& text, const std::string& file);

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }
  bool has(const std::string& key) const;
  std::size_t size() const { return node_.size(); }

  // "file:line:col: path" for messages.
  std::string where() const;
  [[noreturn]] void fail(const std::string& what) const;

  // Requires a mapping whose keys are all in `allowed`.
  void expect_map(std::initializer_list<const char*> allowed) const;
  void expect_keys(const std::vector<std::string>& allowed) const;
  void expect_sequence(std::size_t min_size = 0) const;

  Reader child(const std::string& key) const;  // required key
  Reader at(std::size_t index) const;          // sequence element

  double as_double() const;
  int as_int() const;
  bool as_bool() const;
  std::string as_string() const;
  std::vector<double> as_doubles(int expected_count = -1) const;
  Eigen::Vector3d as_vector3() const;

  double get_double(const std::string& key) const { return child(key).as_double(); }
  double get_double(const std::string& key, double fallback) const;
  int get_int(const std::string& key, int fallback) const;
  bool get_bool(const std::string& key, bool fallback) const;
  std::string get_string(const std::string& key) const { return child(key).as_string(); }
  std::string get_string(const std::string& key, const std::string& fallback) const;

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

}  // namespace opo::yaml
