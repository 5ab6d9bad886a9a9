// `opo sim` results: per-run metrics (paper Tables 1-2 measures), the top-view figure and the
// report comparing the optimised method with the orbiting baseline next to the paper's numbers.
#pragma once

#include <string>
#include <vector>

#include "opo/eval/sim_metrics.h"
#include "opo/sim/closed_loop.h"

namespace opo::apps {

// Top view: room, true boxes (green), each run's estimated boxes and chassis path.
std::vector<unsigned char> render_sim_png(const Scene& scene, const std::vector<const SimRun*>& runs,
                                          const std::string& title);

// Markdown: Table 1 (object modelling) and Table 2 (path, motion time) for the runs, the paper's
// figures for the scene beside them, per-object details and the figure's file name.
std::string sim_report_markdown(const Scene& scene, const std::vector<SimMetrics>& metrics,
                                const std::string& figure_file);
// The report's two tables as plain text for the terminal.
std::string sim_summary_table(const std::vector<SimMetrics>& metrics);

}  // namespace opo::apps
