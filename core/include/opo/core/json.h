// JSON helpers (an adapter header: it exposes nlohmann::json on purpose; include it only where
// JSON is read or written). Parse errors name the file, line and column; lookups name the key
// path ("objects[2].extent: expected 3 numbers").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "opo/core/status.h"

namespace opo::json {

using Json = nlohmann::json;

Result<Json> parse(const std::string& text, const std::string& file);
Result<Json> load_file(const std::string& path);

// Pretty, deterministic text (2-space indent, keys in insertion order, trailing newline).
std::string dump(const Json& j);

// Lookups that report "file: path: what" on error.
Result<double> get_number(const Json& j, const std::string& key, const std::string& where);
Result<std::vector<double>> get_numbers(const Json& j, const std::string& key,
                                        const std::string& where, int expected_count = -1);

Json from_matrix(const Eigen::MatrixXd& m);  // nested rows
Json from_vector(const Eigen::VectorXd& v);
Json from_pose(const Eigen::Isometry3d& T);  // 4x4 row-major nested

}  // namespace opo::json
