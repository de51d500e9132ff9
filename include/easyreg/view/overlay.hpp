#pragma once
// What the server sees, as pictures a surgeon can check (docs/visual-check.md): the active-
// brightness image with the model's visible points placed at the pose and coloured by their
// residual against the measured surface, the region of interest outlined, and two orthographic
// views of the scene cloud against the placed model. Pure rendering: no files, no threads.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/depth_correction.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/types.hpp"
#include "easyreg/core/roi.hpp"

namespace easyreg::view {

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
    bool operator==(const Rgb&) const = default;
};

/// 8-bit RGB, row-major, 3 bytes per pixel.
struct RgbImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels;
    [[nodiscard]] Rgb at(int u, int v) const {
        const std::size_t i = 3 * (static_cast<std::size_t>(v) * width + u);
        return {pixels[i], pixels[i + 1], pixels[i + 2]};
    }
};

inline constexpr Rgb kGood{40, 220, 70}, kFair{245, 205, 40}, kBad{235, 45, 40}, kNoDepth{150, 150, 160};

/// Residual thresholds: at or below `good_mm` green, above `bad_mm` red, yellow between.
struct ResidualColours {
    double good_mm = 1.0;
    double bad_mm = 3.0;
};
/// NaN (no measured depth on the point's pixel) is grey.
[[nodiscard]] Rgb residual_colour(double residual_mm, const ResidualColours& colours = {});

/// The median valid range (mm) of the 5×5 pixels around (u, v), or nullopt with fewer than 5:
/// one pixel's range carries the sensor's noise (about a millimetre), which would paint a
/// correct pose yellow, and a click or a silhouette may land on a flying pixel.
[[nodiscard]] std::optional<double> median_valid_range(const Frame& frame, int u, int v);

/// The pixel a model point (model frame, mm) images to at `T_camera_model`, or nullopt when
/// it is behind the camera or outside the image.
[[nodiscard]] std::optional<Pixel> project_model_point(const CameraModel& camera, const Pose& T_camera_model,
                                                       const Vec3& p_model);

/// One frame as the pipeline saw it: its camera, the depth correction and region in force.
struct SceneView {
    const Frame* frame = nullptr;
    const CameraModel* camera = nullptr;
    Pose T_rig_camera = Pose::Identity();
    std::optional<DepthCorrection> correction;  ///< camera frame
    Region region;                              ///< the user's region, in `region_frame`
    RegionFrame region_frame = RegionFrame::camera;
};

/// A model point as drawn.
struct OverlayPoint {
    Pixel pixel;
    Vec3 p_camera_mm;
    std::optional<Vec3> normal_camera;  ///< the model's outward normal there, camera frame
    double residual_mm;  ///< to the measured (corrected) surface, point to plane; NaN: no depth there
};

/// Model points the camera sees at the pose: facing it, inside the image, and not behind the
/// model's own nearer surface; each with its residual against this frame's measured range
/// (depth correction applied, as the pipeline applies it).
[[nodiscard]] std::vector<OverlayPoint> visible_model_points(const SceneView& view, const PointCloud& model,
                                                             const Pose& T_camera_model);

struct OverlayStyle {
    ResidualColours colours;
    bool refused = false;  ///< a registration candidate the gate refused: every point red
};

/// The active-brightness image (contrast stretched), the points, the region outline: W × H.
[[nodiscard]] RgbImage render_overlay(const SceneView& view, const std::vector<OverlayPoint>& points,
                                      const OverlayStyle& style = {});

/// Two orthographic views stacked, each `side` × `side`: front (camera x right, y down) and
/// side (camera z right, y down) of the measured scene near the model (grey) and the placed
/// model points (coloured as in the overlay). Without points: the scene alone, centred.
[[nodiscard]] RgbImage render_orthographic_views(const SceneView& view, const std::vector<OverlayPoint>& points,
                                                 const OverlayStyle& style, int side);

/// The snapshot picture: overlay, the two views beside it, the caption lines below.
[[nodiscard]] RgbImage render_snapshot(const SceneView& view, const std::vector<OverlayPoint>& points,
                                       const OverlayStyle& style, const std::vector<std::string>& caption);

[[nodiscard]] std::vector<std::uint8_t> encode_png(const RgbImage& image);
[[nodiscard]] std::vector<std::uint8_t> encode_jpeg(const RgbImage& image, int quality = 85);

}  // namespace easyreg::view
