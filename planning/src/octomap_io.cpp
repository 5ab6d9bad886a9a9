// OctoMap adapter: the only planning file that includes OctoMap headers.
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <filesystem>
#include <memory>

#include "opo/core/stderr_capture.h"
#include "opo/planning/distance_field.h"

namespace opo {

Result<std::vector<Eigen::Vector3d>> load_octomap_occupied(const std::string& path,
                                                           double floor_z_m, double* resolution) {
  if (!std::filesystem::exists(path)) return Status::not_found("map '" + path + "' does not exist");
  std::unique_ptr<octomap::OcTree> tree;
  StderrCapture chatter;  // OctoMap reports what is wrong on stderr; it goes into the message
  if (path.size() > 3 && path.substr(path.size() - 3) == ".ot") {
    std::unique_ptr<octomap::AbstractOcTree> a(octomap::AbstractOcTree::read(path));
    tree.reset(dynamic_cast<octomap::OcTree*>(a.release()));
  } else {
    tree = std::make_unique<octomap::OcTree>(0.05);
    if (!tree->readBinary(path)) tree.reset();
  }
  const std::string said = chatter.text();
  if (!tree)
    return Status::parse_error("map '" + path + "' is not a readable OctoMap (.bt or .ot)" +
                               (said.empty() ? "" : " (OctoMap: " + said + ")"));
  if (resolution) *resolution = tree->getResolution();
  std::vector<Eigen::Vector3d> pts;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    const double half = 0.5 * it.getSize();
    const double step = tree->getResolution();
    // Expand coarse leaves into resolution-sized samples.
    for (double x = it.getX() - half + 0.5 * step; x < it.getX() + half; x += step)
      for (double y = it.getY() - half + 0.5 * step; y < it.getY() + half; y += step)
        for (double z = it.getZ() - half + 0.5 * step; z < it.getZ() + half; z += step)
          if (z >= floor_z_m) pts.emplace_back(x, y, z);
  }
  return pts;
}

}  // namespace opo
