#pragma once
// Loading and saving camera models.
//  * .npy  — a Research Mode unit-ray table, float32/float64, shape (H*W, 3) or (H, W, 3),
//            row-major (index v*W + u); (N, 3) tables must be square (512x512 for AHAT).
//  * .json — {"model": "pinhole", "width", "height", "fx", "fy", "cx", "cy",
//             "distortion": [k1, k2, p1, p2, k3]} or
//            {"model": "unit_ray_table", "rays_npy": "table.npy"} (path relative to the JSON).
//  * .ecam — EasyREG's binary camera file (docs/recording.md, "Camera block"), the same block
//            a recording's header carries.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "easyreg/core/camera_model.hpp"

namespace easyreg {

[[nodiscard]] std::unique_ptr<CameraModel> load_camera(const std::filesystem::path& path);
[[nodiscard]] std::unique_ptr<UnitRayTableCamera> load_unit_ray_table_npy(
    const std::filesystem::path& path);

void save_camera_ecam(const std::filesystem::path& path, const CameraModel& camera);
void save_camera_json(const std::filesystem::path& path, const PinholeCamera& camera);

/// The binary camera block (docs/recording.md). `context` names the source in errors.
[[nodiscard]] std::vector<std::uint8_t> serialize_camera(const CameraModel& camera);
[[nodiscard]] std::unique_ptr<CameraModel> deserialize_camera(const std::uint8_t* data,
                                                              std::size_t size,
                                                              const std::string& context,
                                                              std::size_t* consumed = nullptr);

}  // namespace easyreg
