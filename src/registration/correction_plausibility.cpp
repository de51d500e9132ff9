#include "easyreg/registration/correction_plausibility.hpp"

#include <cmath>
#include <cstdio>

#include "easyreg/core/stats.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {
namespace {

double median_abs(std::vector<double> v) {
    for (double& x : v) x = std::abs(x);
    return median(v);
}

std::string mm(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
}

}  // namespace

std::optional<std::string> implausible_correction(const DepthCorrectionFit& fit, const CorrectionLimits& limits) {
    const DepthCorrection& c = fit.correction;
    const double offset = std::abs(c.range_offset_mm) + c.T_corrected_measured.translation().norm();
    const double rotation = rotation_angle_deg(c.T_corrected_measured.linear());
    const std::string bound = " (AHAT's material biases are a few mm): were the tool points traced on the surface?";
    if (!std::isfinite(offset) || !std::isfinite(c.incidence_mm) || !std::isfinite(rotation))
        return std::string("the fit is not finite");
    if (offset > limits.max_offset_mm)
        return "it would move the surface " + mm(offset) + " mm, more than " + mm(limits.max_offset_mm) + " mm" + bound;
    if (std::abs(c.incidence_mm) > limits.max_incidence_mm)
        return "its tilt term is " + mm(c.incidence_mm) + " mm, more than " + mm(limits.max_incidence_mm) + " mm" + bound;
    if (rotation > limits.max_rotation_deg)
        return "it would rotate the surface " + mm(rotation) + " deg, more than " + mm(limits.max_rotation_deg) + " deg";
    if (fit.tool_points > 0 && fit.paired < limits.min_paired_fraction * fit.tool_points)
        return "only " + std::to_string(fit.paired) + " of " + std::to_string(fit.tool_points) +
               " tool points lie near the measured surface";
    // Judged where the fit could measure: a grazing pair's window median is the pairing's
    // error, not the tracing's (depth_correction.cpp), so those pairs say nothing about whether
    // the tool points traced one surface.
    const bool facing = !fit.residual_mm.empty();
    if (!facing && fit.after.distance_mm.empty()) return std::nullopt;
    const double residual = facing ? median_abs(fit.residual_mm) : fit.after.median_mm();
    if (residual > limits.max_residual_mm)
        return "the tool points still lie " + mm(residual) + " mm (median) from the corrected surface" +
               (facing ? " where it faces the camera" : "") + ", more than " + mm(limits.max_residual_mm) +
               " mm: they do not trace one surface";
    return std::nullopt;
}

}  // namespace easyreg
