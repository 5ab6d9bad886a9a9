#include "opo/mapping/object_map.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_map>

#include "opo/core/geometry.h"
#include "opo/perception/cloud.h"

namespace opo {

SegmentationConfig object_crop_segmentation() {
  SegmentationConfig s;
  s.normal_window_px = 2;      // 5 x 5 at half resolution = 10 px at full resolution,
  s.normal_window_stride = 2;  // sampled 3 x 3
  s.max_edge_base_m = 0.012;   // neighbours are twice as far apart at half resolution
  s.max_edge_depth_slope = 0.008;
  s.min_segment_points = 40;
  return s;
}
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

long long voxel_key(const Eigen::Vector3f& p, double voxel) {
  const Eigen::Vector3i c = (p.cast<double>() / voxel).array().floor().cast<int>();
  return voxel_cell_key(c.x(), c.y(), c.z());
}

std::unordered_map<long long, std::size_t> voxel_index(const std::vector<Eigen::Vector3f>& pts, double voxel) {
  std::unordered_map<long long, std::size_t> index;
  index.reserve(pts.size() * 2);
  for (std::size_t i = 0; i < pts.size(); ++i) index.emplace(voxel_key(pts[i], voxel), i);
  return index;
}

}  // namespace

double weighted_percentile(std::vector<std::pair<double, float>>* values, double q) {
  auto& v = *values;
  if (v.empty()) return 0.0;
  double total = 0.0;
  for (const auto& e : v) total += e.second;
  double target = std::clamp(q, 0.0, 1.0) * total;  // weight still to pass on the left
  // Quickselect by weight: split at the median value, keep the side where the target falls.
  auto lo = v.begin(), hi = v.end();
  while (hi - lo > 1) {
    auto mid = lo + (hi - lo) / 2;
    std::nth_element(lo, mid, hi);
    double left = 0.0;
    for (auto it = lo; it != mid; ++it) left += it->second;
    if (target <= left) {
      hi = mid;
    } else if (target <= left + mid->second) {
      return mid->first;
    } else {
      target -= left + mid->second;
      lo = mid + 1;
    }
  }
  return (lo == hi ? std::prev(lo) : lo)->first;  // lo == hi: rounding left the target past the end
}

namespace {

// merge_voxels with the cloud's voxel index kept between calls (an object's cloud only grows by
// merges, so the index is in step when it has one entry per point; else it is rebuilt).
void merge_indexed(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                   const std::vector<Eigen::Vector3f>& other_points, const std::vector<float>& other_hits, double voxel,
                   std::unordered_map<long long, std::size_t>* index) {
  hits->resize(points->size(), 1.0f);
  if (index->size() != points->size()) *index = voxel_index(*points, voxel);
  for (std::size_t i = 0; i < other_points.size(); ++i) {
    const float h = i < other_hits.size() ? other_hits[i] : 1.0f;
    auto [it, fresh] = index->emplace(voxel_key(other_points[i], voxel), points->size());
    if (fresh) {
      points->push_back(other_points[i]);
      hits->push_back(h);
    } else {
      (*hits)[it->second] += h;
    }
  }
}

void add_frame_indexed(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                       const std::vector<Eigen::Vector3f>& frame_points, double voxel,
                       std::unordered_map<long long, std::size_t>* index) {
  // One point per voxel of the frame (its first, finite ones only), one hit each.
  const std::vector<Eigen::Vector3f> frame_voxels = voxel_downsample(frame_points, voxel);
  merge_indexed(points, hits, frame_voxels, std::vector<float>(frame_voxels.size(), 1.0f), voxel, index);
}

}  // namespace

void merge_voxels(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                  const std::vector<Eigen::Vector3f>& other_points, const std::vector<float>& other_hits,
                  double voxel) {
  std::unordered_map<long long, std::size_t> index;
  merge_indexed(points, hits, other_points, other_hits, voxel, &index);
}

void add_frame_to_voxels(std::vector<Eigen::Vector3f>* points, std::vector<float>* hits,
                         const std::vector<Eigen::Vector3f>& frame_points, double voxel) {
  std::unordered_map<long long, std::size_t> index;
  add_frame_indexed(points, hits, frame_points, voxel, &index);
}

namespace {

// The footprint of a point set at a given yaw: robust extents (percentiles, weighted when weights
// are given) on at most 4000 evenly strided points (percentiles are robust to the striding); the
// box of the smallest footprint evaluated so far is kept.
class FootprintSearch {
 public:
  FootprintSearch(const std::vector<Eigen::Vector3f>& all_pts, double q, const std::vector<float>* all_w) : q_(q) {
    if (all_w && all_w->size() != all_pts.size()) all_w = nullptr;
    weighted_ = all_w != nullptr;
    const std::size_t stride = std::max<std::size_t>(1, all_pts.size() / 4000);
    for (std::size_t i = 0; i < all_pts.size(); i += stride) {
      pts_.push_back(all_pts[i]);
      if (all_w) w_.push_back((*all_w)[i]);
    }
    xs_.resize(pts_.size());
    ys_.resize(pts_.size());
    wv_.resize(weighted_ ? pts_.size() : 0);
    std::vector<double> zs(pts_.size());
    for (std::size_t i = 0; i < pts_.size(); ++i) zs[i] = pts_[i].z();
    std::tie(z0_, z1_) = range(zs);
  }
  double evaluate(double yaw) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      xs_[i] = c * pts_[i].x() + s * pts_[i].y();
      ys_[i] = -s * pts_[i].x() + c * pts_[i].y();
    }
    const auto [x0, x1] = range(xs_);
    const auto [y0, y1] = range(ys_);
    const double area = (x1 - x0) * (y1 - y0);
    if (area < best_area_) {
      best_area_ = area;
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      best_.yaw_rad = yaw;
      best_.center = {c * cx - s * cy, s * cx + c * cy, 0.5 * (z0_ + z1_)};
      best_.extent = {std::max(x1 - x0, 0.01), std::max(y1 - y0, 0.01), std::max(z1_ - z0_, 0.01)};
    }
    return area;
  }
  // The best box with its yaw in [0, 90) degrees (the same box modulo a quarter turn with the
  // extents swapped).
  GravityBox best() const {
    GravityBox b = best_;
    const double turns = std::floor(b.yaw_rad / (0.5 * kPi));
    b.yaw_rad -= turns * 0.5 * kPi;
    if (b.yaw_rad >= 0.5 * kPi) b.yaw_rad -= 0.5 * kPi;  // rounding
    if (static_cast<long>(turns) % 2 != 0) std::swap(b.extent.x(), b.extent.y());
    return b;
  }
  double best_yaw() const { return best_.yaw_rad; }

 private:
  std::pair<double, double> range(std::vector<double>& vals) {
    if (!weighted_) return {percentile(vals, q_), percentile(vals, 1.0 - q_)};
    for (std::size_t i = 0; i < vals.size(); ++i) wv_[i] = {vals[i], w_[i]};
    const double lo = weighted_percentile(&wv_, q_);
    return {lo, weighted_percentile(&wv_, 1.0 - q_)};
  }
  double q_;
  bool weighted_ = false;
  std::vector<Eigen::Vector3f> pts_;
  std::vector<float> w_;
  std::vector<double> xs_, ys_;
  std::vector<std::pair<double, float>> wv_;
  double z0_ = 0.0, z1_ = 0.0;
  double best_area_ = 1e18;
  GravityBox best_;
};

}  // namespace

GravityBox fit_gravity_box(const std::vector<Eigen::Vector3f>& all_pts, double q, const std::vector<float>* all_w) {
  if (all_pts.empty()) return GravityBox();
  FootprintSearch search(all_pts, q, all_w);
  // Coarse 5-degree search, 1-degree refinement around the best, then a golden-section search
  // over the degree on either side (the best area seen is kept, so the refinement never loses).
  constexpr double kDeg = kPi / 180.0;
  for (int deg = 0; deg < 90; deg += 5) search.evaluate(deg * kDeg);
  const double coarse = search.best_yaw();
  for (int d = -4; d <= 4; ++d)
    if (d != 0) search.evaluate(coarse + d * kDeg);
  const double fine = search.best_yaw();
  constexpr double kGolden = 0.6180339887498949;
  double a = fine - kDeg, b = fine + kDeg;
  double x1 = b - kGolden * (b - a), x2 = a + kGolden * (b - a);
  double f1 = search.evaluate(x1), f2 = search.evaluate(x2);
  while (b - a > 0.02 * kDeg) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kGolden * (b - a);
      f1 = search.evaluate(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kGolden * (b - a);
      f2 = search.evaluate(x2);
    }
  }
  return search.best();
}

GravityBox fit_gravity_box_at_yaw(const std::vector<Eigen::Vector3f>& points, double yaw_rad, double q,
                                  const std::vector<float>* weights) {
  if (points.empty()) return GravityBox();
  FootprintSearch search(points, q, weights);
  search.evaluate(yaw_rad);
  return search.best();
}

std::vector<FrameObject> extract_frame_objects(const RgbdFrame& frame, const PinholeCamera& cam,
                                               const Eigen::Isometry3d& T_wc, const ObjectMapConfig& cfg) {
  std::vector<FrameObject> out;
  const PointCloud cloud = depth_to_cloud(frame, cam);
  SegmentationConfig seg = cfg.segmentation;
  seg.gravity_up = T_wc.linear().transpose() * Eigen::Vector3d::UnitZ();  // world z is up
  auto to_world = [&](const std::vector<Eigen::Vector3f>& pc) {
    std::vector<Eigen::Vector3f> w;
    w.reserve(pc.size());
    const Eigen::Matrix3f R = T_wc.linear().cast<float>();
    const Eigen::Vector3f t = T_wc.translation().cast<float>();
    for (const auto& p : pc) w.push_back(R * p + t);
    return w;
  };
  if (!frame.instance_mask.empty()) {  // instance masks: one object per id
    std::unordered_map<int, std::size_t> index;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const int id = frame.instance_mask[i];
      if (id == 0 || !cloud.valid(i)) continue;
      auto it = index.find(id);
      if (it == index.end()) {
        it = index.emplace(id, out.size()).first;
        const bool named = id < static_cast<int>(frame.instance_labels.size()) && !frame.instance_labels[id].empty();
        out.push_back({{}, {}, named ? frame.instance_labels[id] : "instance_" + std::to_string(id)});
      }
      out[it->second].points_world.push_back(cloud.points[i]);
      out[it->second].pixels.push_back(static_cast<int>(i));
    }
    std::vector<FrameObject> kept;
    for (auto& [id, k] : index) {
      FrameObject& o = out[k];
      o.truncated = std::find(frame.truncated_ids.begin(), frame.truncated_ids.end(), id) != frame.truncated_ids.end();
    }
    for (auto& o : out) {
      if (static_cast<int>(o.points_world.size()) < cfg.min_cluster_points) continue;
      o.points_world = to_world(o.points_world);
      kept.push_back(std::move(o));
    }
    return kept;
  }
  if (!frame.detections.empty()) {
    for (const Detection2d& d : frame.detections) {
      if (d.score < cfg.min_detection_score) continue;
      // Crop the organised cloud to the box (clamped to the image).
      const int u0 = std::clamp(static_cast<int>(d.x_min_px), 0, cloud.width - 1);
      const int v0 = std::clamp(static_cast<int>(d.y_min_px), 0, cloud.height - 1);
      const int u1 = std::clamp(static_cast<int>(d.x_min_px + d.width_px), u0 + 1, cloud.width);
      const int v1 = std::clamp(static_cast<int>(d.y_min_px + d.height_px), v0 + 1, cloud.height);
      const int st = std::max(1, cfg.crop_pixel_stride);
      PointCloud crop;
      crop.width = (u1 - u0 + st - 1) / st;
      crop.height = (v1 - v0 + st - 1) / st;
      for (int v = v0; v < v1; v += st)
        for (int u = u0; u < u1; u += st) crop.points.push_back(cloud.points[static_cast<std::size_t>(v) * cloud.width + u]);
      if (!cloud.rgba.empty())
        for (int v = v0; v < v1; v += st)
          for (int u = u0; u < u1; u += st) crop.rgba.push_back(cloud.rgba[static_cast<std::size_t>(v) * cloud.width + u]);
      SegmentationConfig s2 = seg;
      s2.min_plane_points = std::min(seg.min_plane_points, static_cast<int>(crop.size() / 10));
      const SegmentationResult r = segment_cloud(crop, s2);
      if (r.num_segments == 0) continue;
      // The detected object is the segment that fills the centre of the box (not the largest:
      // background through the box can be larger).
      std::vector<int> central(r.num_segments + 2, 0);
      for (int v = crop.height / 4; v < 3 * crop.height / 4; ++v)
        for (int u = crop.width / 4; u < 3 * crop.width / 4; ++u) ++central[r.labels[static_cast<std::size_t>(v) * crop.width + u]];
      std::uint32_t best_label = 2;
      for (int l = 2; l < r.num_segments + 2; ++l)
        if (central[l] > central[best_label]) best_label = static_cast<std::uint32_t>(l);
      std::vector<Eigen::Vector3f> pts;
      std::vector<int> pixels;
      for (std::size_t i = 0; i < crop.size(); ++i) {
        if (r.labels[i] != best_label) continue;
        pts.push_back(crop.points[i]);
        const int cu = u0 + st * (static_cast<int>(i) % crop.width), cv = v0 + st * (static_cast<int>(i) / crop.width);
        for (int dv = 0; dv < st && cv + dv < v1; ++dv)
          for (int du = 0; du < st && cu + du < u1; ++du) pixels.push_back((cv + dv) * cloud.width + (cu + du));
      }
      if (static_cast<int>(pts.size()) * st * st < cfg.min_cluster_points) continue;
      out.push_back({to_world(pts), std::move(pixels), d.label.empty() ? "object" : d.label});
    }
    return out;
  }
  if (cfg.detections_only) return out;
  const SegmentationResult r = segment_cloud(cloud, seg);
  std::vector<FrameObject> segs(r.num_segments);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (r.labels[i] >= 2) {
      segs[r.labels[i] - 2].points_world.push_back(cloud.points[i]);
      segs[r.labels[i] - 2].pixels.push_back(static_cast<int>(i));
    }
  for (auto& s : segs) {
    if (static_cast<int>(s.points_world.size()) < cfg.min_cluster_points) continue;
    s.points_world = to_world(s.points_world);
    s.label = "object";
    out.push_back(std::move(s));
  }
  return out;
}

void ObjectMap::refit(MapObject* o) const {
  if (o->sdf && static_cast<int>(o->sdf->surface_points().size()) >= config_.min_surface_points) {
    o->face_support =
        o->sdf->fit(&o->box, &o->ellipsoid, config_.box_percentile, config_.min_normal_support, &o->yaw_from_faces).support;
    o->fitted_from_sdf = true;
    return;
  }
  o->fitted_from_sdf = false;
  o->yaw_from_faces = false;
  o->face_support = 0.0;
  // Each voxel weighs as many frames as saw it: stray voxels of noisy or blurred views (seen
  // once) are trimmed by the percentiles instead of stretching the box.
  const bool partial = o->points.empty();
  o->box = fit_gravity_box(partial ? o->partial_points : o->points, config_.box_percentile,
                           partial ? &o->partial_hits : &o->point_hits);
  o->ellipsoid = o->box.circumscribed_ellipsoid();
  o->ellipsoid.radii /= std::sqrt(3.0);  // inscribed: semi-axes = half extents
}

void ObjectMap::integrate(const FrameObject& object, const RgbdFrame* frame, const PinholeCamera* camera,
                          const Eigen::Isometry3d* T_wc) {
  const std::vector<Eigen::Vector3f>& cluster = object.points_world;
  const std::string& label = object.label;
  if (static_cast<int>(cluster.size()) < config_.min_cluster_points) return;
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : cluster) c += p;
  c /= static_cast<float>(cluster.size());
  const GravityBox cb = fit_gravity_box(cluster, config_.box_percentile);
  if (cb.extent.z() < config_.min_object_height_m) return;
  MapObject* target = nullptr;
  double best = 1e18;
  for (auto& o : objects_) {
    if (!label.empty() && !o.label.empty() && label != o.label) continue;
    const double d = (o.box.center - c.cast<double>()).head<2>().norm();
    const double reach = 0.5 * (o.box.extent.head<2>().norm() + cb.extent.head<2>().norm()) * 0.5 +
                         config_.association_distance_m;
    if (d < reach && d < best) {
      best = d;
      target = &o;
    }
  }
  if (!target) {
    objects_.push_back(MapObject{});
    target = &objects_.back();
    target->id = next_id_++;
    target->label = label;
  }
  if (object.truncated) {
    add_frame_indexed(&target->partial_points, &target->partial_hits, cluster, config_.voxel_m, &partial_index_[target->id]);
  } else {
    add_frame_indexed(&target->points, &target->point_hits, cluster, config_.voxel_m, &complete_index_[target->id]);
  }
  if (frame && camera && T_wc && !object.pixels.empty() && !object.truncated) {
    if (!target->sdf) {
      // Voxels for the object's size (its first complete view's box), truncation in proportion.
      const double vox = config_.sdf_voxels_across > 0
                             ? std::clamp(cb.extent.head<2>().maxCoeff() / config_.sdf_voxels_across,
                                          std::min(config_.sdf_min_voxel_m, config_.sdf_voxel_m), config_.sdf_voxel_m)
                             : config_.sdf_voxel_m;
      target->sdf = std::make_shared<ObjectSdf>(cb, vox, config_.sdf_truncation_m * vox / config_.sdf_voxel_m,
                                                config_.sdf_margin_m);
    } else {
      target->sdf->cover(cb, config_.sdf_margin_m);  // a part not seen before
    }
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(frame->depth.width) * frame->depth.height, 0);
    for (int px : object.pixels) mask[px] = 1;
    target->sdf->integrate(frame->depth, mask, *camera, *T_wc, config_.sdf_depth_noise_per_m);
  }
  ++target->n_observations;
  refit(target);
  target->extent_history.push_back(target->box.extent);
  merge_overlapping();
}

void ObjectMap::merge_overlapping() {
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < objects_.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < objects_.size() && !merged; ++j) {
        MapObject& a = objects_[i];
        MapObject& b = objects_[j];
        if (a.label != b.label) continue;
        const bool overlap = a.box.signed_distance(b.box.center) < 0 || b.box.signed_distance(a.box.center) < 0;
        if (!overlap) continue;
        MapObject& keep = a.n_observations >= b.n_observations ? a : b;
        MapObject& gone = &keep == &a ? b : a;
        merge_indexed(&keep.points, &keep.point_hits, gone.points, gone.point_hits, config_.voxel_m,
                      &complete_index_[keep.id]);
        merge_indexed(&keep.partial_points, &keep.partial_hits, gone.partial_points, gone.partial_hits, config_.voxel_m,
                      &partial_index_[keep.id]);
        complete_index_.erase(gone.id);
        partial_index_.erase(gone.id);
        if (!keep.sdf && gone.sdf) keep.sdf = gone.sdf;
        keep.n_observations += gone.n_observations;
        if (keep.sdf && !keep.points.empty())
          keep.sdf->cover(fit_gravity_box(keep.points, config_.box_percentile), config_.sdf_margin_m);
        objects_.erase(objects_.begin() + static_cast<long>(&gone == &a ? i : j));
        merged = true;
      }
  }
}

void ObjectMap::finalize() {
  merge_overlapping();
  objects_.erase(std::remove_if(objects_.begin(), objects_.end(),
                                [&](const MapObject& o) { return o.n_observations < config_.min_observations; }),
                 objects_.end());
  for (auto& o : objects_) refit(&o);
}

std::vector<ObjectCluster> ObjectMap::clusters(int min_observations) const {
  std::vector<const MapObject*> objs;
  for (const auto& o : objects_)
    if (o.n_observations >= min_observations) objs.push_back(&o);
  const int n = static_cast<int>(objs.size());
  std::vector<int> group(n);
  for (int i = 0; i < n; ++i) group[i] = i;
  auto root = [&](int i) {
    while (group[i] != i) i = group[i] = group[group[i]];
    return i;
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      // Gap between the two boxes, approximated by the footprint-circle distance.
      const auto& a = objs[i]->box;
      const auto& b = objs[j]->box;
      double gap = 1e18;
      for (const auto& p : a.corners()) gap = std::min(gap, b.signed_distance(p));
      for (const auto& p : b.corners()) gap = std::min(gap, a.signed_distance(p));
      if (gap < config_.cluster_gap_m) group[root(i)] = root(j);
    }
  std::vector<ObjectCluster> out;
  std::vector<int> index(n, -1);
  for (int i = 0; i < n; ++i) {
    const int r = root(i);
    if (index[r] < 0) {
      index[r] = static_cast<int>(out.size());
      out.push_back(ObjectCluster{});
      out.back().id = static_cast<int>(out.size()) - 1;
    }
    out[index[r]].object_ids.push_back(objs[i]->id);
  }
  for (auto& c : out) {
    std::vector<Eigen::Vector3f> pts;
    for (int id : c.object_ids)
      for (const auto& o : objects_)
        if (o.id == id) {
          pts.insert(pts.end(), o.points.begin(), o.points.end());
          pts.insert(pts.end(), o.partial_points.begin(), o.partial_points.end());
        }
    c.box = fit_gravity_box(pts, config_.box_percentile);
    c.ellipsoid = c.box.circumscribed_ellipsoid();
    c.ellipsoid.radii /= std::sqrt(3.0);
  }
  return out;
}

}  // namespace opo
