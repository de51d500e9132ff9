// The paper's AABB filter and the pixel window it allows: un-projecting only the window's
// pixels must give the box filter exactly the points the whole frame would (with the real
// AHAT lens, a depth correction in play and a start pose off the truth), while reading a
// small part of the frame.
#include <gtest/gtest.h>

#include <algorithm>

#include "easyreg/core/depth_correction.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/core/model_box_crop.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/sim/scenario.hpp"
#include "easyreg/sim/simulator.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

struct Scene {
    std::unique_ptr<CameraModel> camera;
    Aabb box;
    sim::SimulatedFrame shot;
};

const Scene& scene() {
    static const Scene s = [] {
        Scene out;
        TriangleMesh mesh = read_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
        orient_outward(mesh);
        out.box = bounding_box(prepare_model_from_mesh(mesh).cloud.points);
        out.camera = load_camera(test::bundled_data("ahat/ahat_lut_sttar.npy"));
        const sim::Simulator simulator(mesh, *out.camera, sim::make_scenario(mesh));
        out.shot = simulator.render(0);
        return out;
    }();
    return s;
}

DepthCorrection some_correction() {
    DepthCorrection c;
    c.range_offset_mm = 6.0;
    c.T_corrected_measured.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
    c.T_corrected_measured.translation() = Vec3(2.0, -3.0, 4.0);
    return c;
}

Pose off_truth(const Pose& T_camera_model) {
    Pose T = T_camera_model;
    T.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180.0, Vec3(1, 0.5, 0).normalized()).toRotationMatrix() * T.linear();
    T.translation() += Vec3(8.0, -6.0, 10.0);
    return T;
}

PointCloud boxed(const Frame& frame, const CameraModel& camera, const std::optional<PixelWindow>& window,
                 const DepthCorrection* correction, const Pose& T_camera_model, double margin) {
    FrameCloudParams fp;
    fp.pixel_stride = 2;
    fp.compute_normals = true;
    fp.window = window;
    PointCloud cloud = frame_to_cloud(frame, camera, fp).cloud;
    if (correction) cloud = apply_depth_correction(*correction, cloud);
    return crop_to_model_box(cloud, scene().box, T_camera_model, margin);
}

void expect_same_points(const PointCloud& a, const PointCloud& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
        ASSERT_EQ(a.normals[i], b.normals[i]) << "normal " << i;
    }
}

TEST(ModelBoxCrop, TheWindowGivesTheBoxFilterEveryPointTheWholeFrameWould) {
    const Scene& s = scene();
    const DepthCorrection correction = some_correction();
    for (const Pose& start : {s.shot.T_camera_model, off_truth(s.shot.T_camera_model)})
        for (const DepthCorrection* c : {static_cast<const DepthCorrection*>(nullptr), &correction}) {
            const auto window = model_box_pixel_window(*s.camera, s.box, start, 5.0, c, 3);
            ASSERT_TRUE(window.has_value());
            const PointCloud whole = boxed(s.shot.frame, *s.camera, std::nullopt, c, start, 5.0);
            ASSERT_GT(whole.size(), 1000u);
            expect_same_points(boxed(s.shot.frame, *s.camera, window, c, start, 5.0), whole);
            // ... while reading a small part of the frame (the spine at 500 mm).
            const double share = static_cast<double>((window->u1 - window->u0) * (window->v1 - window->v0)) /
                                 (s.camera->width() * s.camera->height());
            EXPECT_LT(share, 0.45) << "window " << window->u0 << ".." << window->u1 << " x " << window->v0 << ".." << window->v1;
        }
}

TEST(ModelBoxCrop, AWindowTooSmallWouldLosePoints) {
    // The check above can fail: shrink the window by a few pixels and points go missing.
    const Scene& s = scene();
    const Pose& T = s.shot.T_camera_model;
    auto w = *model_box_pixel_window(*s.camera, s.box, T, 5.0, nullptr, 0);
    const std::size_t whole = boxed(s.shot.frame, *s.camera, std::nullopt, nullptr, T, 5.0).size();
    w.u0 += 12, w.u1 -= 12, w.v0 += 12, w.v1 -= 12;
    EXPECT_LT(boxed(s.shot.frame, *s.camera, w, nullptr, T, 5.0).size(), whole);
}

TEST(ModelBoxCrop, NoWindowWhenTheBoxLeavesTheImage) {
    const Scene& s = scene();
    Pose behind = s.shot.T_camera_model;
    behind.translation().z() = 20.0;  // straddles the camera
    EXPECT_FALSE(model_box_pixel_window(*s.camera, s.box, behind, 5.0, nullptr, 3).has_value());
    Pose aside = s.shot.T_camera_model;
    aside.translation().x() += 600.0;  // beyond the lens
    EXPECT_FALSE(model_box_pixel_window(*s.camera, s.box, aside, 5.0, nullptr, 3).has_value());
}

TEST(FrameCloud, AWindowKeepsTheWholeFramesStrideGrid) {
    const Scene& s = scene();
    FrameCloudParams fp;
    fp.pixel_stride = 2;
    const auto whole = frame_to_cloud(s.shot.frame, *s.camera, fp);
    fp.window = PixelWindow{101, 77, 301, 260};  // odd edges: the grid must not shift onto them
    const auto part = frame_to_cloud(s.shot.frame, *s.camera, fp);
    ASSERT_GT(part.pixels.size(), 100u);
    std::size_t expected = 0;
    for (const auto& px : whole.pixels) expected += px.x() >= 101 && px.x() < 301 && px.y() >= 77 && px.y() < 260;
    EXPECT_EQ(part.pixels.size(), expected);
    for (const auto& px : part.pixels) EXPECT_TRUE(px.x() % 2 == 0 && px.y() % 2 == 0);
}

}  // namespace
}  // namespace easyreg
