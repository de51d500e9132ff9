#pragma once
// AHAT frame -> camera-frame point cloud (mm), keeping track of which pixel each point is.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

/// The pixels u0 ≤ u < u1, v0 ≤ v < v1.
struct PixelWindow {
    int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
};

struct FrameCloudParams {
    int pixel_stride = 1;          ///< use every n-th pixel in u and in v (1 = all pixels)
    Region region;                 ///< camera frame; points outside are dropped
    /// Only these pixels (on the same stride grid as the whole frame, so a window gives the
    /// same points as the whole frame there; neighbours for normals may lie outside it).
    std::optional<PixelWindow> window;
    double min_depth_mm = 100.0;   ///< AHAT is not usable closer than about 10 cm
    double max_depth_mm = 1100.0;  ///< AHAT wraps phase beyond about 1055 mm
    /// Normals from the pixel grid (neighbours one stride away), oriented towards the camera.
    /// Points whose neighbours are missing or across a depth edge have no surface to speak of
    /// and are dropped when normals are requested.
    bool compute_normals = false;
    /// The normals' neighbours this many pixels away; 0: one stride. Every pixel's points with
    /// normals from two pixels away keep the stride-2 grid's normal noise.
    int normal_step_px = 0;
    /// Neighbours further apart in depth than this fraction of the depth are an edge, not a
    /// surface (flying pixels live there).
    double edge_depth_fraction = 0.03;
};

struct FrameCloud {
    PointCloud cloud;                  ///< camera frame, mm
    std::vector<Eigen::Vector2i> pixels;  ///< (u, v) of each point
};

[[nodiscard]] FrameCloud frame_to_cloud(const Frame& frame, const CameraModel& camera,
                                        const FrameCloudParams& params = {});

}  // namespace easyreg
