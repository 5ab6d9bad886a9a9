#include "opo/core/json.h"

#include <cmath>

#include "opo/core/io.h"

namespace opo::json {

Result<Json> parse(const std::string& text, const std::string& file) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // Convert the byte offset into line and column.
    std::size_t line = 1, col = 1;
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    for (std::size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string msg = e.what();
    const auto pos = msg.find("syntax error");
    if (pos != std::string::npos) msg = msg.substr(pos);
    return Status::parse_error(file + ":" + std::to_string(line) + ":" + std::to_string(col) +
                               ": invalid JSON: " + msg);
  }
}

Result<Json> load_file(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return text.status();
  return parse(*text, path);
}

std::string dump(const Json& j) { return j.dump(2) + "\n"; }

Result<double> get_number(const Json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) {
    return Status::parse_error(where + ": missing key '" + key + "'");
  }
  const Json& v = j.at(key);
  if (!v.is_number()) return Status::parse_error(where + "." + key + ": expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return Status::parse_error(where + "." + key + ": not finite");
  return d;
}

Result<std::vector<double>> get_numbers(const Json& j, const std::string& key,
                                        const std::string& where, int expected_count) {
  if (!j.is_object() || !j.contains(key)) {
    return Status::parse_error(where + ": missing key '" + key + "'");
  }
  const Json& v = j.at(key);
  if (!v.is_array()) return Status::parse_error(where + "." + key + ": expected a list");
  if (expected_count >= 0 && static_cast<int>(v.size()) != expected_count) {
    return Status::parse_error(where + "." + key + ": expected " + std::to_string(expected_count) +
                               " numbers, got " + std::to_string(v.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) {
      return Status::parse_error(where + "." + key + "[" + std::to_string(i) +
                                 "]: expected a finite number");
    }
    out.push_back(v[i].get<double>());
  }
  return out;
}

Json from_matrix(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (int r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

Json from_vector(const Eigen::VectorXd& v) {
  Json a = Json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

Json from_pose(const Eigen::Isometry3d& T) { return from_matrix(T.matrix()); }

}  // namespace opo::json
