// opo's hand-written algorithms against what its dependencies provide, on the same data in the
// same run: speed (time per cloud, or per distance-field build) and quality as counters
// (docs/dependencies.md).
//  - normals on the four organised mOSD clouds: opo's PCA window against PCL's integral-image
//    normals (and OpenCV's cv::rgbd::RgbdNormals when opencv_rgbd is installed); quality is
//    the mean best-match IoU of opo's segmentation run on each set of normals;
//  - the support plane: opo's normal-aware RANSAC against PCL's SACSegmentation, on mOSD
//    (quality through the segmentation that follows, and the object points each plane
//    swallows) and on the real cabinet keyframes with gravity (the share of frames whose plane
//    is the floor);
//  - segmentation: opo's whole pipeline against PCL pipelines (SAC plane, then Euclidean
//    clustering, or supervoxels + LCCP), mean best-match IoU against the mOSD ground truth;
//  - voxel-grid downsampling: opo's against pcl::VoxelGrid at 1 cm (the same cells);
//  - the planner's distance field: opo's exact EDT against dynamicEDT3D's DynamicEDTOctomap
//    (when installed) on the geb079 OctoMap, errors against brute force.
// Run: taskset -c 0 build/bin/bench_dependencies
#include <benchmark/benchmark.h>

#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <octomap/OcTree.h>
#ifdef OPO_BENCH_DYNAMICEDT3D
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#endif
#ifdef OPO_BENCH_OPENCV_RGBD
#include <opencv2/rgbd.hpp>
#endif

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <set>

#include "opo/datasets/tum.h"
#include "opo/perception/cloud.h"
#include "opo/perception/segmentation.h"
#include "opo/planning/distance_field.h"

namespace {

using PointT = pcl::PointXYZRGBA;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Mosd {
  std::string name;
  opo::PointCloud cloud;
  std::vector<std::uint32_t> truth;
  pcl::PointCloud<PointT>::Ptr pcl_cloud;
  pcl::IndicesPtr valid;
  int truth_segments = 0;  // ground-truth objects (labels >= 20)
};

const std::vector<Mosd>& mosd() {
  static const std::vector<Mosd> clouds = [] {
    std::vector<Mosd> out;
    for (const char* name : {"test1", "test12", "test33", "test44", "test56"}) {
      Mosd m;
      m.name = name;
      m.cloud = opo::load_pcd(std::string(OPO_DATASETS_DIR) + "/mosd/" + name + ".pcd", &m.truth).value();
      m.pcl_cloud.reset(new pcl::PointCloud<PointT>(m.cloud.width, m.cloud.height));
      m.pcl_cloud->is_dense = false;
      m.valid.reset(new pcl::Indices);
      for (std::size_t i = 0; i < m.cloud.size(); ++i) {
        PointT& p = (*m.pcl_cloud)[i];
        p.x = m.cloud.points[i].x();
        p.y = m.cloud.points[i].y();
        p.z = m.cloud.points[i].z();
        p.rgba = m.cloud.rgba.empty() ? 0xffffffffu : m.cloud.rgba[i];
        if (m.cloud.valid(i)) m.valid->push_back(static_cast<int>(i));
      }
      std::set<std::uint32_t> ids;
      for (std::size_t i = 0; i < m.truth.size(); ++i)
        if (m.truth[i] >= 20) ids.insert(m.truth[i]);
      m.truth_segments = static_cast<int>(ids.size());
      out.push_back(std::move(m));
    }
    return out;
  }();
  return clouds;
}

// The organised clouds (four of the five; test56 is a cropped, unorganised cloud, which PCL's
// integral-image normals cannot take). The normals and plane comparisons run on these.
const std::vector<Mosd>& mosd_organised() {
  static const std::vector<Mosd> clouds = [] {
    std::vector<Mosd> out;
    for (const Mosd& m : mosd())
      if (m.cloud.organized()) out.push_back(m);
    return out;
  }();
  return clouds;
}

// The segmentation test's score: mean best-match IoU over all ground-truth objects of the five.
struct IouSum {
  double sum = 0.0;
  int segments = 0;
  void add(const Mosd& m, const std::vector<std::uint32_t>& labels) {
    sum += opo::mean_best_match_iou(m.truth, labels) * m.truth_segments;
    segments += m.truth_segments;
  }
  double mean() const { return segments ? sum / segments : 0.0; }
};

// ---------------------------------------------------------------- normals

std::vector<Eigen::Vector3f> normals_opo(const Mosd& m) {
  return opo::estimate_normals(m.cloud, opo::SegmentationConfig());
}

// PCL's integral-image normals with the parameters of its organised-segmentation tutorial.
std::vector<Eigen::Vector3f> normals_pcl(
    const Mosd& m, pcl::IntegralImageNormalEstimation<PointT, pcl::Normal>::NormalEstimationMethod method) {
  pcl::IntegralImageNormalEstimation<PointT, pcl::Normal> ne;
  ne.setNormalEstimationMethod(method);
  ne.setMaxDepthChangeFactor(0.02f);
  ne.setNormalSmoothingSize(10.0f);
  ne.setInputCloud(m.pcl_cloud);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  std::vector<Eigen::Vector3f> out(m.cloud.size(), Eigen::Vector3f::Constant(kNaN));
  for (std::size_t i = 0; i < out.size(); ++i) {
    Eigen::Vector3f n(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    if (!n.allFinite() || !m.cloud.valid(i)) continue;
    if (n.dot(m.cloud.points[i]) > 0) n = -n;  // towards the sensor, as opo's
    out[i] = n.normalized();
  }
  return out;
}

#ifdef OPO_BENCH_OPENCV_RGBD
// OpenCV's FALS normals on the organised points (mOSD: a Kinect, f = 525 px).
std::vector<Eigen::Vector3f> normals_opencv(const Mosd& m) {
  const cv::Matx33f K(525.f, 0.f, 319.5f, 0.f, 525.f, 239.5f, 0.f, 0.f, 1.f);
  cv::Mat points(m.cloud.height, m.cloud.width, CV_32FC3);
  for (int v = 0; v < m.cloud.height; ++v)
    for (int u = 0; u < m.cloud.width; ++u) {
      const Eigen::Vector3f& p = m.cloud.points[static_cast<std::size_t>(v) * m.cloud.width + u];
      points.at<cv::Vec3f>(v, u) = cv::Vec3f(p.x(), p.y(), p.z());
    }
  cv::rgbd::RgbdNormals rn(m.cloud.height, m.cloud.width, CV_32F, K, 5,
                           cv::rgbd::RgbdNormals::RGBD_NORMALS_METHOD_FALS);
  cv::Mat normals;
  rn(points, normals);
  std::vector<Eigen::Vector3f> out(m.cloud.size(), Eigen::Vector3f::Constant(kNaN));
  for (int v = 0; v < m.cloud.height; ++v)
    for (int u = 0; u < m.cloud.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * m.cloud.width + u;
      const cv::Vec3f c = normals.at<cv::Vec3f>(v, u);
      Eigen::Vector3f n(c[0], c[1], c[2]);
      if (!m.cloud.valid(i) || !n.allFinite() || n.norm() < 0.5f) continue;
      if (n.dot(m.cloud.points[i]) > 0) n = -n;
      out[i] = n.normalized();
    }
  return out;
}
#endif

// Quality of a normal set: opo's plane and region growing on it; the share of valid points
// with a normal; and the noise on a known flat surface, the mean angle between the normals of
// the points within 5 mm of the support plane (the table, away from its edges) and the plane's.
void normals_quality(benchmark::State& state, const std::function<std::vector<Eigen::Vector3f>(const Mosd&)>& f) {
  const opo::SegmentationConfig cfg;
  constexpr double kOnPlaneM = 0.005;
  IouSum iou;
  double with = 0.0, valid = 0.0, angle_sum = 0.0, on_plane = 0.0;
  for (const Mosd& m : mosd_organised()) {
    const auto n = f(m);
    for (std::size_t i = 0; i < n.size(); ++i) {
      valid += m.cloud.valid(i);
      with += m.cloud.valid(i) && n[i].allFinite();
    }
    const opo::SupportPlane plane = opo::fit_support_plane(m.cloud, n, cfg);
    iou.add(m, opo::segment_objects(m.cloud, n, plane, cfg).labels);
    if (!plane.found) continue;
    const Eigen::Vector3f pn = plane.plane.head<3>().cast<float>();
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!m.cloud.valid(i) || !n[i].allFinite()) continue;
      if (std::abs(pn.dot(m.cloud.points[i]) + plane.plane[3]) > kOnPlaneM) continue;
      angle_sum += std::acos(std::min(1.0f, std::abs(pn.dot(n[i])))) * 180.0 / M_PI;
      on_plane += 1.0;
    }
  }
  state.counters["seg_iou"] = iou.mean();
  state.counters["coverage"] = with / valid;
  state.counters["plane_err_deg"] = on_plane > 0 ? angle_sum / on_plane : 0.0;
}

void run_normals(benchmark::State& state, const std::function<std::vector<Eigen::Vector3f>(const Mosd&)>& f) {
  const auto& data = mosd_organised();
  for (auto _ : state)
    for (const Mosd& m : data) benchmark::DoNotOptimize(f(m));
  state.counters["time_per_cloud"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  normals_quality(state, f);
}

void BM_Normals_Opo(benchmark::State& s) { run_normals(s, normals_opo); }
void BM_Normals_PclIntegralCovariance(benchmark::State& s) {
  run_normals(s, [](const Mosd& m) {
    return normals_pcl(m, pcl::IntegralImageNormalEstimation<PointT, pcl::Normal>::COVARIANCE_MATRIX);
  });
}
void BM_Normals_PclIntegralAverage3dGradient(benchmark::State& s) {
  run_normals(s, [](const Mosd& m) {
    return normals_pcl(m, pcl::IntegralImageNormalEstimation<PointT, pcl::Normal>::AVERAGE_3D_GRADIENT);
  });
}
BENCHMARK(BM_Normals_Opo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Normals_PclIntegralCovariance)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Normals_PclIntegralAverage3dGradient)->Unit(benchmark::kMillisecond);
#ifdef OPO_BENCH_OPENCV_RGBD
void BM_Normals_OpenCvRgbdFals(benchmark::State& s) { run_normals(s, normals_opencv); }
BENCHMARK(BM_Normals_OpenCvRgbdFals)->Unit(benchmark::kMillisecond);
#endif

// ---------------------------------------------------------------- support plane

// PCL's RANSAC plane with opo's inlier distance and iterations, unit normal, oriented towards
// the sensor; with config.gravity_up, SACMODEL_PERPENDICULAR_PLANE (normal within
// gravity_angle_deg of it). `inliers`: PCL's inlier count.
std::optional<Eigen::Vector4d> sac_plane(const pcl::PointCloud<PointT>::Ptr& pcl_cloud, const pcl::IndicesPtr& valid,
                                         const opo::SegmentationConfig& cfg, std::size_t* inliers) {
  pcl::SACSegmentation<PointT> sac;
  if (cfg.gravity_up) {
    sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    sac.setAxis(cfg.gravity_up->normalized().cast<float>());
    sac.setEpsAngle(cfg.gravity_angle_deg * M_PI / 180.0);
  } else {
    sac.setModelType(pcl::SACMODEL_PLANE);
  }
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(cfg.plane_distance_m);
  sac.setMaxIterations(cfg.plane_iterations);
  sac.setOptimizeCoefficients(true);
  sac.setInputCloud(pcl_cloud);
  sac.setIndices(valid);
  pcl::ModelCoefficients coef;
  pcl::PointIndices in;
  sac.segment(in, coef);
  *inliers = in.indices.size();
  if (coef.values.size() != 4) return std::nullopt;
  Eigen::Vector4d plane(coef.values[0], coef.values[1], coef.values[2], coef.values[3]);
  plane /= plane.head<3>().norm();
  if (plane[3] < 0) plane = -plane;  // the sensor (origin) on the positive side
  return plane;
}

// PCL's plane, its points classified as opo's are (mark_support_plane).
opo::SupportPlane plane_pcl(const opo::PointCloud& cloud, const pcl::PointCloud<PointT>::Ptr& pcl_cloud,
                            const pcl::IndicesPtr& valid, const std::vector<Eigen::Vector3f>& normals,
                            const opo::SegmentationConfig& cfg) {
  std::size_t inliers = 0;
  const std::optional<Eigen::Vector4d> p = sac_plane(pcl_cloud, valid, cfg, &inliers);
  opo::SupportPlane plane;
  if (!p || static_cast<int>(inliers) < cfg.min_plane_points) return plane;
  plane.found = true;
  plane.plane = *p;
  opo::mark_support_plane(cloud, normals, cfg, &plane);
  return plane;
}

opo::SupportPlane plane_pcl_mosd(const Mosd& m, const std::vector<Eigen::Vector3f>& normals,
                                 const opo::SegmentationConfig& cfg) {
  return plane_pcl(m.cloud, m.pcl_cloud, m.valid, normals, cfg);
}

template <class F>
void run_plane(benchmark::State& state, F fit) {
  const opo::SegmentationConfig cfg;
  const auto& data = mosd_organised();
  std::vector<std::vector<Eigen::Vector3f>> normals;
  for (const Mosd& m : data) normals.push_back(normals_opo(m));
  for (auto _ : state)
    for (std::size_t k = 0; k < data.size(); ++k) benchmark::DoNotOptimize(fit(data[k], normals[k], cfg));
  state.counters["time_per_cloud"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  IouSum iou;
  double object_points = 0.0, swallowed = 0.0;
  for (std::size_t k = 0; k < data.size(); ++k) {
    const opo::SupportPlane plane = fit(data[k], normals[k], cfg);
    for (std::size_t i = 0; i < data[k].truth.size(); ++i)
      if (data[k].truth[i] >= 20 && data[k].cloud.valid(i)) {
        object_points += 1.0;
        swallowed += plane.inlier.empty() ? 0 : plane.inlier[i];
      }
    iou.add(data[k], opo::segment_objects(data[k].cloud, normals[k], plane, cfg).labels);
  }
  state.counters["seg_iou"] = iou.mean();
  state.counters["object_pts_on_plane"] = swallowed / object_points;
}

void BM_SupportPlane_FitSupportPlane(benchmark::State& s) {
  run_plane(s, [](const Mosd& m, const std::vector<Eigen::Vector3f>& n, const opo::SegmentationConfig& c) {
    return opo::fit_support_plane(m.cloud, n, c);
  });
}
void BM_SupportPlane_PclSac(benchmark::State& s) { run_plane(s, plane_pcl_mosd); }
BENCHMARK(BM_SupportPlane_FitSupportPlane)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SupportPlane_PclSac)->Unit(benchmark::kMillisecond);

// The support plane where opo map uses it: the real cabinet keyframes (every fourth), in the
// camera frame, with gravity from the motion-capture poses. Quality: the share of frames whose
// plane is the floor (within 3 cm of the motion-capture frame's z = 0, where TUM's floor is).
struct CabinetFrame {
  opo::PointCloud cloud;
  pcl::PointCloud<PointT>::Ptr pcl_cloud;
  pcl::IndicesPtr valid;
  std::vector<Eigen::Vector3f> normals;
  Eigen::Isometry3d T_world_camera;
};

const std::vector<CabinetFrame>& cabinet() {
  static const std::vector<CabinetFrame> frames = [] {
    std::vector<CabinetFrame> out;
    const opo::TumDataset ds = opo::open_tum_dataset(std::string(OPO_DATASETS_DIR) + "/tum_fr3_cabinet").value();
    for (std::size_t i = 0; i < ds.frames.size(); i += 4) {
      const opo::RgbdFrame fr = opo::load_tum_frame(ds, i).value();
      CabinetFrame f;
      f.cloud = opo::depth_to_cloud(fr, ds.intrinsics);
      f.T_world_camera = *fr.T_world_camera;
      f.pcl_cloud.reset(new pcl::PointCloud<PointT>(f.cloud.width, f.cloud.height));
      f.valid.reset(new pcl::Indices);
      for (std::size_t k = 0; k < f.cloud.size(); ++k) {
        (*f.pcl_cloud)[k].getVector3fMap() = f.cloud.points[k];
        if (f.cloud.valid(k)) f.valid->push_back(static_cast<int>(k));
      }
      f.normals = opo::estimate_normals(f.cloud, opo::SegmentationConfig());
      out.push_back(std::move(f));
    }
    return out;
  }();
  return frames;
}

template <class F>
void run_plane_gravity(benchmark::State& state, F fit) {
  const auto& data = cabinet();
  auto config = [](const CabinetFrame& f) {
    opo::SegmentationConfig c;
    c.gravity_up = f.T_world_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
    return c;
  };
  for (auto _ : state)
    for (const CabinetFrame& f : data) benchmark::DoNotOptimize(fit(f, config(f)));
  state.counters["time_per_frame"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  constexpr double kFloorTolM = 0.03;
  int floor = 0;
  for (const CabinetFrame& f : data) {
    const opo::SupportPlane p = fit(f, config(f));
    if (!p.found) continue;
    const Eigen::Vector3d n_w = f.T_world_camera.linear() * p.plane.head<3>();
    const double d_w = p.plane[3] - n_w.dot(f.T_world_camera.translation());
    floor += std::abs(n_w.z()) > 0.9 && std::abs(d_w / n_w.z()) < kFloorTolM;
  }
  state.counters["floor_share"] = double(floor) / data.size();
}

void BM_SupportPlaneGravity_FitSupportPlane(benchmark::State& s) {
  run_plane_gravity(s, [](const CabinetFrame& f, const opo::SegmentationConfig& c) {
    return opo::fit_support_plane(f.cloud, f.normals, c);
  });
}
void BM_SupportPlaneGravity_PclSacPerpendicular(benchmark::State& s) {
  run_plane_gravity(s, [](const CabinetFrame& f, const opo::SegmentationConfig& c) {
    return plane_pcl(f.cloud, f.pcl_cloud, f.valid, f.normals, c);
  });
}
BENCHMARK(BM_SupportPlaneGravity_FitSupportPlane)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SupportPlaneGravity_PclSacPerpendicular)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- segmentation

// The PCL front end of both PCL pipelines: SAC plane, then the points off it and above it.
pcl::IndicesPtr points_above_pcl_plane(const Mosd& m, std::vector<std::uint32_t>* labels) {
  const opo::SegmentationConfig cfg;
  std::size_t inliers = 0;
  const Eigen::Vector4f pl =
      sac_plane(m.pcl_cloud, m.valid, cfg, &inliers).value_or(Eigen::Vector4d::Zero()).cast<float>();
  labels->assign(m.cloud.size(), 0);
  pcl::IndicesPtr rest(new pcl::Indices);
  for (int i : *m.valid) {
    const float d = pl.head<3>().dot(m.cloud.points[i]) + pl[3];
    if (std::abs(d) < cfg.plane_distance_m)
      (*labels)[i] = 1;
    else if (d > 0)
      rest->push_back(i);
  }
  return rest;
}

std::vector<std::uint32_t> segment_pcl_euclidean(const Mosd& m) {
  std::vector<std::uint32_t> labels;
  const pcl::IndicesPtr rest = points_above_pcl_plane(m, &labels);
  pcl::search::KdTree<PointT>::Ptr tree(new pcl::search::KdTree<PointT>);
  tree->setInputCloud(m.pcl_cloud, rest);
  pcl::EuclideanClusterExtraction<PointT> ec;
  ec.setClusterTolerance(0.01);  // the segmentation test's Euclidean reference
  ec.setMinClusterSize(opo::SegmentationConfig().min_segment_points);
  ec.setSearchMethod(tree);
  ec.setInputCloud(m.pcl_cloud);
  ec.setIndices(rest);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  for (std::size_t c = 0; c < clusters.size(); ++c)
    for (int i : clusters[c].indices) labels[i] = static_cast<std::uint32_t>(2 + c);
  return labels;
}

// Supervoxels + LCCP with the parameters of PCL's LCCP example; `extended`: its extended
// convexity (k = 1) and sanity criterion, as Stein et al. recommend for cluttered scenes.
std::vector<std::uint32_t> segment_pcl_lccp(const Mosd& m, bool extended) {
  std::vector<std::uint32_t> labels;
  const pcl::IndicesPtr rest = points_above_pcl_plane(m, &labels);
  pcl::PointCloud<PointT>::Ptr objects(new pcl::PointCloud<PointT>);
  for (int i : *rest) objects->push_back((*m.pcl_cloud)[i]);
  constexpr float kVoxel = 0.0075f, kSeed = 0.03f;
  pcl::SupervoxelClustering<PointT> super(kVoxel, kSeed);
  super.setUseSingleCameraTransform(false);
  super.setInputCloud(objects);
  super.setColorImportance(0.0f);
  super.setSpatialImportance(1.0f);
  super.setNormalImportance(4.0f);
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> supervoxels;
  super.extract(supervoxels);
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  super.getSupervoxelAdjacency(adjacency);
  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(10.0f);
  lccp.setSanityCheck(extended);
  lccp.setSmoothnessCheck(true, kVoxel, kSeed, 0.1f);
  lccp.setKFactor(extended ? 1 : 0);
  lccp.setInputSupervoxels(supervoxels, adjacency);
  lccp.setMinSegmentSize(0);
  lccp.segment();
  pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = super.getLabeledCloud();
  lccp.relabelCloud(*labelled);
  for (std::size_t k = 0; k < rest->size(); ++k)
    if ((*labelled)[k].label > 0) labels[(*rest)[k]] = (*labelled)[k].label + 1;
  return labels;
}

template <class F>
void run_segmentation(benchmark::State& state, F segment) {
  const auto& data = mosd();
  for (auto _ : state)
    for (const Mosd& m : data) benchmark::DoNotOptimize(segment(m));
  state.counters["time_per_cloud"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  IouSum iou;
  for (const Mosd& m : data) iou.add(m, segment(m));
  state.counters["seg_iou"] = iou.mean();
}

void BM_Segmentation_Opo(benchmark::State& s) {
  run_segmentation(s, [](const Mosd& m) { return opo::segment_cloud(m.cloud, opo::SegmentationConfig()).labels; });
}
void BM_Segmentation_PclSacEuclidean(benchmark::State& s) { run_segmentation(s, segment_pcl_euclidean); }
void BM_Segmentation_PclSacSupervoxelLccp(benchmark::State& s) {
  run_segmentation(s, [](const Mosd& m) { return segment_pcl_lccp(m, false); });
}
void BM_Segmentation_PclSacSupervoxelLccpExtended(benchmark::State& s) {
  run_segmentation(s, [](const Mosd& m) { return segment_pcl_lccp(m, true); });
}
BENCHMARK(BM_Segmentation_Opo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Segmentation_PclSacEuclidean)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Segmentation_PclSacSupervoxelLccp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Segmentation_PclSacSupervoxelLccpExtended)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- voxel grid

constexpr double kVoxelM = 0.01;

void BM_VoxelGrid_Opo(benchmark::State& state) {
  const auto& data = mosd();
  std::size_t cells = 0;
  for (auto _ : state) {
    cells = 0;
    for (const Mosd& m : data) cells += opo::voxel_downsample(m.cloud.points, kVoxelM).size();
  }
  state.counters["time_per_cloud"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["cells"] = static_cast<double>(cells);
}

void BM_VoxelGrid_Pcl(benchmark::State& state) {
  const auto& data = mosd();
  std::size_t cells = 0;
  pcl::PointCloud<PointT> out;
  for (auto _ : state) {
    cells = 0;
    for (const Mosd& m : data) {
      pcl::VoxelGrid<PointT> vg;
      vg.setLeafSize(kVoxelM, kVoxelM, kVoxelM);
      vg.setInputCloud(m.pcl_cloud);
      vg.filter(out);
      cells += out.size();
    }
  }
  state.counters["time_per_cloud"] = benchmark::Counter(double(state.iterations()) * data.size(),
                                                        benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["cells"] = static_cast<double>(cells);
}
BENCHMARK(BM_VoxelGrid_Opo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxelGrid_Pcl)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- distance field

struct Edt {
  octomap::OcTree tree{0.1};
  std::vector<Eigen::Vector3d> occupied;
  double resolution = 0.1;
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> queries;  // cell centres, uniformly at random in the box
  std::vector<double> truth;             // brute force: distance to the nearest occupied centre
};

const Edt& edt() {
  static const Edt e = [] {
    Edt out;
    const std::string path = std::string(OPO_DATASETS_DIR) + "/octomap/geb079.bt";
    out.tree.readBinary(path);
    out.tree.expand();  // leaves at full resolution
    out.resolution = out.tree.getResolution();
    out.occupied = opo::load_octomap_occupied(path, -std::numeric_limits<double>::infinity(), &out.resolution).value();
    double x0, y0, z0, x1, y1, z1;
    out.tree.getMetricMin(x0, y0, z0);
    out.tree.getMetricMax(x1, y1, z1);
    out.min = Eigen::Vector3d(x0, y0, z0);
    out.max = Eigen::Vector3d(x1, y1, z1);
    std::mt19937 rng(3);
    const Eigen::Vector3i cells = ((out.max - out.min) / out.resolution).array().floor().cast<int>();
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d c(std::uniform_int_distribution<int>(0, cells.x() - 1)(rng),
                              std::uniform_int_distribution<int>(0, cells.y() - 1)(rng),
                              std::uniform_int_distribution<int>(0, cells.z() - 1)(rng));
      const Eigen::Vector3d q = out.min + (c.array() + 0.5).matrix() * out.resolution;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& o : out.occupied) best = std::min(best, (o - q).squaredNorm());
      out.queries.push_back(q);
      out.truth.push_back(std::sqrt(best));
    }
    return out;
  }();
  return e;
}

void BM_DistanceField_Opo(benchmark::State& state) {
  const Edt& e = edt();
  for (auto _ : state) benchmark::DoNotOptimize(opo::DistanceField(e.occupied, e.min, e.max, e.resolution));
  const opo::DistanceField f(e.occupied, e.min, e.max, e.resolution);
  double max_err = 0.0, sum_err = 0.0;
  for (std::size_t k = 0; k < e.queries.size(); ++k) {
    // opo's field is the distance to the nearest occupied cell's surface: centre minus half a cell.
    const double err = std::abs(f.cell_distance(e.queries[k]) - std::max(0.0, e.truth[k] - 0.5 * e.resolution));
    max_err = std::max(max_err, err);
    sum_err += err;
  }
  state.counters["cells"] = ((e.max - e.min) / e.resolution).prod();
  state.counters["resolution_m"] = e.resolution;
  state.counters["max_err_cells"] = max_err / e.resolution;
  state.counters["mean_err_cells"] = sum_err / e.queries.size() / e.resolution;
}
BENCHMARK(BM_DistanceField_Opo)->Unit(benchmark::kMillisecond);

#ifdef OPO_BENCH_DYNAMICEDT3D
// DynamicEDTOctomap over the same box, distances computed out to max_dist (the argument, cm).
void BM_DistanceField_DynamicEdt3d(benchmark::State& state) {
  const Edt& e = edt();
  const float max_dist = static_cast<float>(state.range(0)) / 100.0f;
  octomap::OcTree tree(e.tree);
  const octomap::point3d lo(e.min.x(), e.min.y(), e.min.z()), hi(e.max.x(), e.max.y(), e.max.z());
  for (auto _ : state) {
    DynamicEDTOctomap d(max_dist, &tree, lo, hi, false);
    d.update();
    benchmark::DoNotOptimize(d.getDistance(lo));
  }
  DynamicEDTOctomap d(max_dist, &tree, lo, hi, false);
  d.update();
  double max_err = 0.0, sum_err = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < e.queries.size(); ++k) {
    if (e.truth[k] >= max_dist) continue;  // beyond what it computes
    const octomap::point3d q(e.queries[k].x(), e.queries[k].y(), e.queries[k].z());
    const double err = std::abs(d.getDistance(q) - e.truth[k]);
    max_err = std::max(max_err, err);
    sum_err += err;
    ++n;
  }
  state.counters["max_err_cells"] = max_err / e.resolution;
  state.counters["mean_err_cells"] = n ? sum_err / n / e.resolution : 0.0;
  state.counters["queries"] = n;
}
BENCHMARK(BM_DistanceField_DynamicEdt3d)->Arg(100)->Arg(10000)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

BENCHMARK_MAIN();
