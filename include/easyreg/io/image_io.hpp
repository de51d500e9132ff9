#pragma once
// Reading calibration photographs and writing the corner-coverage picture (PNG).
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/image.hpp"

namespace easyreg {

/// Any image OpenCV reads (PNG, JPEG, …) as 8-bit gray. Throws InputError when unreadable.
[[nodiscard]] GrayImage read_gray_image(const std::filesystem::path& path);

/// Where the chessboard corners fell over the image (one colour per image, the image frame's
/// outline), so a user sees which parts of the field the calibration has covered. Atomic write.
void save_corner_coverage_png(const std::filesystem::path& path, int width, int height,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners_per_image);

/// OpenCV FileStorage YAML: image_width, image_height, camera_model "pinhole", camera_matrix,
/// distortion_coefficients (k1 k2 p1 p2 k3), plus the given scalar extras. Atomic write.
void save_camera_yaml(const std::filesystem::path& path, const PinholeIntrinsics& camera,
                      const std::vector<std::pair<std::string, double>>& extras = {});

/// Reads a file written by save_camera_yaml (or OpenCV's own calibration sample output).
[[nodiscard]] PinholeIntrinsics read_camera_yaml(const std::filesystem::path& path);

/// The fisheye form: camera_model "fisheye", four distortion coefficients k1..k4.
void save_camera_yaml(const std::filesystem::path& path, const FisheyeIntrinsics& camera,
                      const std::vector<std::pair<std::string, double>>& extras = {});
/// Either model, as its camera_model key says (absent: pinhole).
[[nodiscard]] std::unique_ptr<CameraModel> read_camera_model_yaml(const std::filesystem::path& path);

}  // namespace easyreg
