// The surface map of what the depth correction leaves: the kernel mean of the tool points'
// residuals near each model point, shrunk to 0 where samples are few, 0 out of reach. What it
// buys the tracked pose on the served path is held by tests/test_every_anatomy.cpp's bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "easyreg/registration/surface_bias.hpp"

namespace easyreg {
namespace {

PointCloud plane_grid(double step_mm, int n) {
    PointCloud c;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            c.points.emplace_back(i * step_mm, j * step_mm, 0.0);
            c.normals.emplace_back(0, 0, 1);
        }
    return c;
}

TEST(SurfaceBias, MapsEachResidualOntoTheSurfaceNearItAndNothingElsewhere) {
    const PointCloud model = plane_grid(2.0, 60);  // 120 mm square
    std::vector<Vec3> at;
    std::vector<double> mm;
    for (int k = 0; k < 25; ++k) {  // a dense patch reading 2 mm too far around (20, 20) ...
        at.emplace_back(10.0 + 4.0 * (k % 5), 10.0 + 4.0 * (k / 5), 0.0);
        mm.push_back(2.0);
    }
    at.emplace_back(90.0, 90.0, 0.0);  // ... and one lone sample of -1.5 mm at (90, 90)
    mm.push_back(-1.5);
    const SurfaceBiasParams p{6.0, 15.0, 0.5};  // kernel, reach, prior: stated here, not the defaults
    const auto map = surface_bias_map(model, at, mm, p);
    auto value_at = [&](double x, double y) { return map[static_cast<std::size_t>(std::lround(x / 2.0) * 60 + std::lround(y / 2.0))]; };
    EXPECT_NEAR(value_at(18, 18), 2.0, 0.15);   // many samples near: their value
    EXPECT_NEAR(value_at(90, 90), -1.0, 0.01);  // one sample on the point: shrunk by the prior, 1 / (1 + 0.5)
    EXPECT_GT(value_at(96, 90), -1.0);          // fades with distance ...
    EXPECT_LT(value_at(96, 90), -0.3);
    EXPECT_EQ(value_at(60, 60), 0.0f);          // ... and is 0 beyond reach (15 mm)
    EXPECT_EQ(value_at(44, 10), 0.0f);  // 18 mm from the patch's edge
}

TEST(SurfaceBias, RefusesSamplesWithoutTheirResiduals) {
    EXPECT_THROW((void)surface_bias_map(plane_grid(2.0, 3), {Vec3::Zero()}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace easyreg
