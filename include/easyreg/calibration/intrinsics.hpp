#pragma once
// Checkerboard intrinsics (paper: "Camera Calibration and Registration"): chessboard corners
// with sub-pixel refinement, OpenCV's calibration on a calibration split, reprojection error
// on the held-out split (the paper: 70/30 of 100 AHAT reflectivity frames, 0.148 ± 0.053 px
// and 0.162 ± 0.040 px). OpenCV stays inside the .cpp; images come in as 8-bit gray buffers.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/image.hpp"

namespace easyreg {

struct ChessboardSpec {
    int cols = 9, rows = 6;  ///< inner corners
    double square_mm = 25.0;
};


/// The board's inner corners in OpenCV's order (row by row), sub-pixel refined; nullopt when
/// the whole board is not found.
[[nodiscard]] std::optional<std::vector<Eigen::Vector2d>> detect_chessboard(const GrayImage& image,
                                                                             const ChessboardSpec& board);

/// The board's corner positions in its own frame (mm, z = 0), in detection order.
[[nodiscard]] std::vector<Vec3> chessboard_points(const ChessboardSpec& board);

struct IntrinsicsParams {
    double eval_fraction = 0.3;   ///< held out for evaluation (0: calibrate on every image)
    std::uint64_t seed = 1;       ///< which images are held out
    bool fix_aspect_ratio = false;///< fx = fy (OpenCV's CALIB_FIX_ASPECT_RATIO)
    bool fisheye = false;         ///< OpenCV's fisheye model (wide lenses: AHAT) instead of pinhole
    /// Reject a calibration board whose reprojection error is over `outlier_factor` × the median
    /// and over `outlier_floor_px` (a misdetection drags every parameter), then fit again.
    bool reject_outliers = true;
    double outlier_factor = 4.0;
    double outlier_floor_px = 1.5;
    int min_calibration_images = 3;
};

struct ImageCalibration {
    std::string name;
    bool found = false;           ///< the whole board was detected
    std::string rejected_reason;  ///< why not, when not
    bool held_out = false;        ///< in the evaluation split
    double rmse_px = 0.0;         ///< reprojection RMSE of its corners
    std::vector<Eigen::Vector2d> corners;  ///< pixels, OpenCV order
};

struct IntrinsicsResult {
    PinholeIntrinsics camera;          ///< the pinhole fit (when not fisheye)
    std::optional<FisheyeIntrinsics> fisheye;  ///< the fisheye fit, when asked for
    double opencv_rms_px = 0.0;   ///< calibrateCamera's own RMS over the calibration corners
    double calibration_mean_px = 0.0, calibration_sd_px = 0.0;  ///< per-image RMSE, calibration split
    double evaluation_mean_px = 0.0, evaluation_sd_px = 0.0;    ///< per-image RMSE, held-out split
    int calibration_images = 0, evaluation_images = 0;
    std::vector<ImageCalibration> images;  ///< every input, in input order
};

/// `progress(done, total)` is called after each image's detection. An image of another size than
/// most of them is rejected with that reason. Throws std::invalid_argument when the board is found
/// in fewer than `min_calibration_images` calibration images.
[[nodiscard]] IntrinsicsResult calibrate_intrinsics(const std::vector<GrayImage>& images, const ChessboardSpec& board,
                                                    const IntrinsicsParams& params = {},
                                                    const std::function<void(int, int)>& progress = {});

}  // namespace easyreg
