// opo eval's figure: per metric, every scene's paired difference ours - orbiting (green where
// ours is better, red where worse) with the mean and its 95 % confidence interval.
#pragma once

#include <string>
#include <vector>

#include "opo/eval/batch_summary.h"

namespace opo::apps {

std::vector<unsigned char> render_eval_png(const EvalSummary& summary, const std::string& title);

}  // namespace opo::apps
