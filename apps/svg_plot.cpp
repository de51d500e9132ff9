#include "svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace easyreg::cli {
namespace {

// Distinguishable colours (Tableau 20, dark halves first).
const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                          "#7f7f7f", "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896"};

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else o += c;
    }
    return o;
}

}  // namespace

std::string render_svg(const PlotSpec& spec, const std::vector<PlotPanel>& panels) {
    const int cols = std::max(1, spec.columns);
    const int rows = static_cast<int>((panels.size() + cols - 1) / cols);
    const double pw = 420, ph = 300, ml = 60, mr = 15, mt = 30, mb = 45, legend_w = 220;
    const double W = cols * pw + legend_w, H = rows * ph + 40;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    for (const auto& p : panels)
        for (const auto& s : p.series)
            for (std::size_t i = 0; i < s.x.size(); ++i) {
                if (spec.log_y && s.y[i] <= 0) continue;
                const double y = spec.log_y ? std::log10(s.y[i]) : s.y[i];
                xmin = std::min(xmin, s.x[i]), xmax = std::max(xmax, s.x[i]);
                ymin = std::min(ymin, y), ymax = std::max(ymax, y);
            }
    if (!std::isfinite(xmin) || !std::isfinite(ymin)) xmin = ymin = 0.0, xmax = ymax = 1.0;  // no data
    if (!(xmax > xmin)) xmax = xmin + 1;
    if (spec.log_y) ymin = std::floor(ymin), ymax = std::ceil(ymax);
    if (!(ymax > ymin)) ymax = ymin + 1;
    std::ostringstream o;
    o << std::fixed << std::setprecision(1);
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
      << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
    o << "<text x='" << W / 2 << "' y='20' text-anchor='middle' font-size='14'>" << esc(spec.title) << "</text>\n";
    std::vector<std::string> names;
    std::vector<bool> dashed;
    for (std::size_t k = 0; k < panels.size(); ++k) {
        const double ox = (k % cols) * pw, oy = 30 + (k / cols) * ph;
        const double x0 = ox + ml, x1 = ox + pw - mr, y0 = oy + ph - mb, y1 = oy + mt;
        auto X = [&](double x) { return x0 + (x - xmin) / (xmax - xmin) * (x1 - x0); };
        auto Y = [&](double y) { return y0 - (y - ymin) / (ymax - ymin) * (y0 - y1); };
        o << "<rect x='" << x0 << "' y='" << y1 << "' width='" << x1 - x0 << "' height='" << y0 - y1
          << "' fill='none' stroke='#999'/>\n";
        o << "<text x='" << (x0 + x1) / 2 << "' y='" << y1 - 8 << "' text-anchor='middle'>" << esc(panels[k].title)
          << "</text>\n";
        for (double yt = ymin; yt <= ymax + 1e-9; yt += spec.log_y ? 1.0 : (ymax - ymin) / 5) {
            const std::string label = spec.log_y ? (std::ostringstream() << std::pow(10.0, yt)).str()
                                                 : (std::ostringstream() << yt).str();
            o << "<line x1='" << x0 << "' x2='" << x1 << "' y1='" << Y(yt) << "' y2='" << Y(yt)
              << "' stroke='#eee'/><text x='" << x0 - 4 << "' y='" << Y(yt) + 4 << "' text-anchor='end'>" << label
              << "</text>\n";
        }
        for (int i = 0; i <= 5; ++i) {
            const double xt = xmin + i * (xmax - xmin) / 5;
            o << "<text x='" << X(xt) << "' y='" << y0 + 14 << "' text-anchor='middle'>" << std::setprecision(0) << xt
              << std::setprecision(1) << "</text>\n";
        }
        o << "<text x='" << (x0 + x1) / 2 << "' y='" << y0 + 32 << "' text-anchor='middle'>" << esc(spec.x_label)
          << "</text>\n<text transform='translate(" << ox + 14 << "," << (y0 + y1) / 2
          << ") rotate(-90)' text-anchor='middle'>" << esc(spec.y_label) << "</text>\n";
        for (const auto& s : panels[k].series) {
            auto it = std::find(names.begin(), names.end(), s.name);
            const std::size_t ci = it == names.end() ? names.size() : static_cast<std::size_t>(it - names.begin());
            if (it == names.end()) names.push_back(s.name), dashed.push_back(s.dashed);
            o << "<polyline fill='none' stroke-width='1.6' stroke='" << kColours[ci % 14] << "'"
              << (s.dashed ? " stroke-dasharray='5,3'" : "") << " points='";
            for (std::size_t i = 0; i < s.x.size(); ++i) {
                if (spec.log_y && s.y[i] <= 0) continue;
                o << X(s.x[i]) << "," << Y(spec.log_y ? std::log10(s.y[i]) : s.y[i]) << " ";
            }
            o << "'/>\n";
        }
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
        const double lx = cols * pw + 10, ly = 50 + i * 18.0;
        o << "<line x1='" << lx << "' x2='" << lx + 24 << "' y1='" << ly << "' y2='" << ly << "' stroke-width='3' stroke='"
          << kColours[i % 14] << "'" << (dashed[i] ? " stroke-dasharray='5,3'" : "") << "/><text x='" << lx + 30 << "' y='" << ly + 4 << "'>" << esc(names[i]) << "</text>\n";
    }
    o << "</svg>\n";
    return o.str();
}

}  // namespace easyreg::cli
