#pragma once
// A small SVG line chart (panels of series, log or linear y): enough for a person to look at a
// benchmark's curves without any plotting library.
#include <string>
#include <vector>

namespace easyreg::cli {

struct PlotSeries {
    std::string name;
    std::vector<double> x, y;  ///< y <= 0 is skipped on a log axis
    bool dashed = false;       ///< e.g. library baselines beside our own rows
};

struct PlotPanel {
    std::string title;
    std::vector<PlotSeries> series;
};

struct PlotSpec {
    std::string title, x_label, y_label;
    bool log_y = true;
    int columns = 2;
};

/// The whole chart as SVG text: panels in a grid, one shared legend.
[[nodiscard]] std::string render_svg(const PlotSpec& spec, const std::vector<PlotPanel>& panels);

}  // namespace easyreg::cli
