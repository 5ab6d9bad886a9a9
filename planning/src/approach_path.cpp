#include "opo/planning/approach_path.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace opo {

namespace {

// How much the chassis disc at p clears the map (at every body height) and the target beyond the
// required clearances (m; < 0: blocked).
double clearance_excess(const Eigen::Vector2d& p, const GravityBox& target, const DistanceField* map,
                        const ApproachGridConfig& cfg) {
  double excess = target.signed_distance(Eigen::Vector3d(p.x(), p.y(), target.center.z())) - cfg.object_clearance_m;
  if (map)
    for (double z : cfg.body_heights_m)
      excess = std::min(excess, map->distance(Eigen::Vector3d(p.x(), p.y(), z)) - cfg.chassis_clearance_m);
  return excess;
}

// The grid over the start, the goal and a margin; costs evaluated lazily per cell.
class Grid {
 public:
  Grid(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const GravityBox& target, const DistanceField* map,
       const ApproachGridConfig& cfg)
      : target_(target), map_(map), cfg_(cfg) {
    lo_ = a.cwiseMin(b).array() - cfg.padding_m;
    const Eigen::Vector2d hi = a.cwiseMax(b).array() + cfg.padding_m;
    nx_ = static_cast<int>(std::ceil((hi.x() - lo_.x()) / cfg.resolution_m)) + 1;
    ny_ = static_cast<int>(std::ceil((hi.y() - lo_.y()) / cfg.resolution_m)) + 1;
    penalty_.assign(static_cast<std::size_t>(nx_) * ny_, -1.0f);
  }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int index(int x, int y) const { return y * nx_ + x; }
  Eigen::Vector2i cell(const Eigen::Vector2d& p) const {
    return {std::clamp(static_cast<int>(std::lround((p.x() - lo_.x()) / cfg_.resolution_m)), 0, nx_ - 1),
            std::clamp(static_cast<int>(std::lround((p.y() - lo_.y()) / cfg_.resolution_m)), 0, ny_ - 1)};
  }
  Eigen::Vector2d centre(int x, int y) const { return lo_ + cfg_.resolution_m * Eigen::Vector2d(x, y); }
  // Cost per metre of crossing the cell: 1 far from everything, up to 2 within the comfort
  // margin, kBlockedCostFactor where the chassis does not fit.
  double cost_factor(int x, int y) const {
    float& c = penalty_[static_cast<std::size_t>(index(x, y))];
    if (c < 0) c = static_cast<float>(evaluate(centre(x, y)));
    return c;
  }
 private:
  double evaluate(const Eigen::Vector2d& p) const {
    const double e = clearance_excess(p, target_, map_, cfg_);
    if (e < 0) return kBlockedCostFactor;
    if (cfg_.comfort_margin_m > 0 && e < cfg_.comfort_margin_m) return 2.0 - e / cfg_.comfort_margin_m;
    return 1.0;
  }
  const GravityBox& target_;
  const DistanceField* map_;
  const ApproachGridConfig& cfg_;
  Eigen::Vector2d lo_;
  int nx_ = 0, ny_ = 0;
  mutable std::vector<float> penalty_;
};

constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

// Best-first search over the grid; heuristic_weight 0 is Dijkstra. Returns the goal's cost and
// fills came_from (-1 = none).
double search(const Grid& g, int start, int goal, double heuristic_weight, std::vector<int>* came_from, int* expanded) {
  const double res = g.centre(1, 0).x() - g.centre(0, 0).x();
  const std::size_t n = static_cast<std::size_t>(g.nx()) * g.ny();
  std::vector<double> cost(n, std::numeric_limits<double>::infinity());
  std::vector<bool> closed(n, false);
  came_from->assign(n, -1);
  const int gx = goal % g.nx(), gy = goal / g.nx();
  auto h = [&](int i) { return heuristic_weight * res * std::hypot(i % g.nx() - gx, i / g.nx() - gy); };
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  cost[start] = 0;
  open.push({h(start), start});
  while (!open.empty()) {
    const int i = open.top().second;
    open.pop();
    if (closed[i]) continue;
    closed[i] = true;
    ++*expanded;
    if (i == goal) return cost[i];
    const int x = i % g.nx(), y = i / g.nx();
    for (int k = 0; k < 8; ++k) {
      const int xn = x + kDx[k], yn = y + kDy[k];
      if (xn < 0 || yn < 0 || xn >= g.nx() || yn >= g.ny()) continue;
      const int j = g.index(xn, yn);
      if (closed[j]) continue;
      // A step costs its length times the mean of its two cells' factors.
      const double step = res * (k < 4 ? 1.0 : std::sqrt(2.0)) * 0.5 * (g.cost_factor(x, y) + g.cost_factor(xn, yn));
      if (cost[i] + step < cost[j]) {
        cost[j] = cost[i] + step;
        (*came_from)[j] = i;
        open.push({cost[j] + h(j), j});
      }
    }
  }
  return std::numeric_limits<double>::infinity();  // unreachable: the grid is connected
}

}  // namespace

bool approach_cell_free(const Eigen::Vector2d& p, const GravityBox& target, const DistanceField* map,
                        const ApproachGridConfig& cfg) {
  return clearance_excess(p, target, map, cfg) >= 0;
}

ApproachPath plan_approach_path(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, const GravityBox& target,
                                const DistanceField* map, const ApproachGridConfig& cfg) {
  ApproachPath out;
  const Grid g(start, goal, target, map, cfg);
  const Eigen::Vector2i s = g.cell(start), t = g.cell(goal);
  std::vector<int> came_from;
  out.cost = search(g, g.index(s.x(), s.y()), g.index(t.x(), t.y()), 1.0, &came_from, &out.expanded);
  std::vector<int> cells;
  for (int i = g.index(t.x(), t.y()); i >= 0; i = came_from[i]) cells.push_back(i);
  std::reverse(cells.begin(), cells.end());
  for (int i : cells) out.crosses_blocked = out.crosses_blocked || g.cost_factor(i % g.nx(), i / g.nx()) >= kBlockedCostFactor;
  // Shortcut (string pulling): from each kept corner, go on along the path while the straight
  // segment (sampled at half a cell) crosses no blocked cell - or, where the search itself had to
  // cross blocked cells, no more of them than it did.
  auto blocked = [&](int i) { return g.cost_factor(i % g.nx(), i / g.nx()) >= kBlockedCostFactor; };
  auto segment_ok = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool may_cross) {
    if (may_cross) return true;
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * cfg.resolution_m))));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector2i c = g.cell(a + (b - a) * (double(k) / steps));
      if (g.cost_factor(c.x(), c.y()) >= kBlockedCostFactor) return false;
    }
    return true;
  };
  auto point = [&](std::size_t k) {
    if (k == 0) return start;
    if (k + 1 == cells.size()) return goal;
    return g.centre(cells[k] % g.nx(), cells[k] / g.nx());
  };
  out.points.push_back(start);
  std::size_t k = 0;
  while (k + 1 < cells.size()) {
    bool crossed = blocked(cells[k]);
    std::size_t best = k + 1;
    for (std::size_t j = k + 1; j < cells.size(); ++j) {
      crossed = crossed || blocked(cells[j]);
      if (!segment_ok(point(k), point(j), crossed)) break;
      best = j;
    }
    k = best;
    out.points.push_back(point(k));
  }
  if (out.points.size() == 1) out.points.push_back(goal);
  for (std::size_t i = 1; i < out.points.size(); ++i) out.length_m += (out.points[i] - out.points[i - 1]).norm();
  return out;
}

double approach_path_reference_cost(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                                    const GravityBox& target, const DistanceField* map,
                                    const ApproachGridConfig& cfg) {
  const Grid g(start, goal, target, map, cfg);
  const Eigen::Vector2i s = g.cell(start), t = g.cell(goal);
  std::vector<int> came_from;
  int expanded = 0;
  return search(g, g.index(s.x(), s.y()), g.index(t.x(), t.y()), 0.0, &came_from, &expanded);
}

}  // namespace opo
