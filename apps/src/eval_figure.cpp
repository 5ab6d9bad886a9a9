#include "eval_figure.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace opo::apps {
namespace {

std::string num(double v, int decimals) { return format_value(v, decimals, true); }

const cv::Scalar kBetter(60, 160, 60), kWorse(50, 50, 210), kTie(150, 150, 150), kMean(200, 110, 20);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& col = cv::Scalar(0, 0, 0)) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, col, 1, cv::LINE_AA);
}

// One metric's panel in the rectangle r.
void draw_panel(cv::Mat& img, const cv::Rect& r, const EvalPairedStat& st, const std::vector<EvalSceneResult>& scenes) {
  const EvalMetric& m = st.metric;
  text(img, m.label + (m.higher_is_better ? "  (higher is better)" : "  (lower is better)"), {r.x + 6, r.y + 18}, 0.45);
  const cv::Rect plot(r.x + 62, r.y + 30, r.width - 74, r.height - 70);  // below: scene numbers, then the statistics
  cv::rectangle(img, plot, cv::Scalar(200, 200, 200), 1);
  if (scenes.empty()) return;
  double lo = 0.0, hi = 0.0;
  for (const EvalSceneResult& s : scenes) {
    lo = std::min(lo, s.diff.at(m.key));
    hi = std::max(hi, s.diff.at(m.key));
  }
  if (std::isfinite(st.ci_low)) lo = std::min(lo, st.ci_low), hi = std::max(hi, st.ci_high);
  if (hi - lo < 1e-12) hi = lo + 1.0;
  const double pad = 0.08 * (hi - lo);
  lo -= pad;
  hi += pad;
  auto y_of = [&](double v) { return plot.y + static_cast<int>(std::lround((hi - v) / (hi - lo) * plot.height)); };
  const int n = static_cast<int>(scenes.size());
  auto x_of = [&](int i) { return plot.x + static_cast<int>(std::lround((i + 0.5) * plot.width / n)); };
  // The mean's confidence band and the mean, then zero, then the scenes.
  if (std::isfinite(st.ci_low)) {
    cv::Mat band = img.clone();
    cv::rectangle(band, cv::Point(plot.x + 1, y_of(st.ci_high)), cv::Point(plot.x + plot.width - 1, y_of(st.ci_low)),
                  cv::Scalar(240, 200, 150), cv::FILLED);
    cv::addWeighted(band, 0.6, img, 0.4, 0.0, img);
  }
  cv::line(img, {plot.x, y_of(0.0)}, {plot.x + plot.width, y_of(0.0)}, cv::Scalar(90, 90, 90), 1);
  cv::line(img, {plot.x, y_of(st.mean_diff)}, {plot.x + plot.width, y_of(st.mean_diff)}, kMean, 2, cv::LINE_AA);
  for (int i = 0; i < n; ++i) {
    const double d = scenes[static_cast<std::size_t>(i)].diff.at(m.key);
    const cv::Scalar col = d == 0.0 ? kTie : ((d > 0) == m.higher_is_better ? kBetter : kWorse);
    cv::circle(img, {x_of(i), y_of(d)}, 4, col, cv::FILLED, cv::LINE_AA);
    if (n <= 30 || i % 5 == 0) text(img, std::to_string(i + 1), {x_of(i) - 5, plot.y + plot.height + 14}, 0.32);
  }
  const int d = m.decimals;
  text(img, num(hi - pad, d), {r.x + 2, plot.y + 10}, 0.33);
  text(img, num(lo + pad, d), {r.x + 2, plot.y + plot.height - 2}, 0.33);
  text(img, "0", {r.x + 50, y_of(0.0) + 4}, 0.33);
  std::ostringstream ci;
  ci << "mean " << num(st.mean_diff, d);
  if (std::isfinite(st.ci_low)) ci << "  95% CI [" << num(st.ci_low, d) << ", " << num(st.ci_high, d) << "]";
  ci << "  win " << std::fixed << std::setprecision(2) << st.win_rate;
  text(img, ci.str(), {plot.x, r.y + r.height - 12}, 0.4, kMean);
}

}  // namespace

std::vector<unsigned char> render_eval_png(const EvalSummary& s, const std::string& title) {
  const int cols = 3, panel_w = 460, panel_h = 260, head = 64;
  const std::size_t shown = std::min<std::size_t>(9, s.stats.size());
  const int rows = std::max(1, static_cast<int>((shown + cols - 1) / cols));
  cv::Mat img(head + rows * panel_h, cols * panel_w, CV_8UC3, cv::Scalar(255, 255, 255));
  text(img, title, {8, 22}, 0.6);
  std::ostringstream sub;
  sub << s.scenes.size() << " scenes (numbered as in summary.md), each the mean over its seeds; dots: ours - orbiting, "
      << "green where ours is better, red where worse; blue: the mean and its 95% CI";
  text(img, sub.str(), {8, 46}, 0.42);
  if (shown == 0) text(img, "no paired runs: both methods must finish on a scene and seed", {8, head + 30}, 0.5);
  for (std::size_t k = 0; k < shown; ++k) {
    const cv::Rect r(static_cast<int>(k % cols) * panel_w, head + static_cast<int>(k / cols) * panel_h, panel_w, panel_h);
    draw_panel(img, r, s.stats[k], s.scenes);
  }
  std::vector<unsigned char> png;
  cv::imencode(".png", img, png);
  return png;
}

}  // namespace opo::apps
