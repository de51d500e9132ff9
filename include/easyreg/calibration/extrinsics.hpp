#pragma once
// RGB–AHAT extrinsics (paper: "Camera Calibration and Registration"): the same chessboard seen
// by both cameras, its corners placed in 3-D by each camera, the rigid transform between the
// two point sets by least squares (SVD, determinant fix), then a joint refinement of both
// cameras' reprojection errors (Ceres). Intrinsics are held fixed.
#include <vector>

#include "easyreg/calibration/intrinsics.hpp"

namespace easyreg {

/// One board pose seen by both cameras: corners in detection order, pixels.
struct StereoView {
    std::vector<Eigen::Vector2d> rgb_corners, ahat_corners;
};

struct ExtrinsicsResult {
    Pose T_ahat_rgb_svd = Pose::Identity();  ///< the closed-form answer
    Pose T_ahat_rgb = Pose::Identity();      ///< after the joint refinement
    /// The board corners placed by the RGB camera, projected into the AHAT image through
    /// T_ahat_rgb, against the detected AHAT corners (paper: 0.832 px).
    double rmse_rgb_in_ahat_px_svd = 0.0, rmse_rgb_in_ahat_px = 0.0;
    double rmse_joint_px = 0.0;              ///< both cameras' corners after the refinement
    int views = 0;
};

/// Throws std::invalid_argument with fewer than 2 views or corner counts that do not match.
[[nodiscard]] ExtrinsicsResult calibrate_extrinsics(const PinholeIntrinsics& rgb, const PinholeIntrinsics& ahat,
                                                    const ChessboardSpec& board, const std::vector<StereoView>& views);

}  // namespace easyreg
