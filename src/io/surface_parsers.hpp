#pragma once
// Format parsers behind read_surface, each taking the whole file's bytes.
#include <cstdint>
#include <string>
#include <vector>

#include "easyreg/io/mesh_io.hpp"

namespace easyreg::detail {
SurfaceData parse_ply(const std::vector<std::uint8_t>& bytes, const std::string& file);
SurfaceData parse_stl(const std::vector<std::uint8_t>& bytes, const std::string& file);
SurfaceData parse_obj(const std::vector<std::uint8_t>& bytes, const std::string& file);
/// Checks the header's claimed sizes against `bytes` (the file's), then reads `file` through PCL.
SurfaceData read_pcd(const std::vector<std::uint8_t>& bytes, const std::string& file);
}  // namespace easyreg::detail
