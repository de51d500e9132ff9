#pragma once
// One JSON spelling for the values every EasyREG file and message shares — poses, points,
// regions — and one strict reader for objects: an unknown key is an error naming it, never
// silently ignored (a misspelt key in a config or an events file must not pass unnoticed).
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <type_traits>
#include <string_view>
#include <utility>
#include <vector>

#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

/// A rigid pose as 16 numbers, the 4x4 matrix row by row (mm for the translation).
[[nodiscard]] nlohmann::json pose_to_json(const Pose& T);
/// Reads 16 numbers (a 4x4, row-major), 12 (its top three rows, as earlier events files
/// wrote), or the hand-written form {"translation_mm": [x,y,z], "rotation_deg": [rx,ry,rz]}
/// (a rotation vector in degrees; both keys optional) that scenario files use. Throws
/// std::invalid_argument naming `what` when the shape is wrong or the matrix is not rigid.
[[nodiscard]] Pose pose_from_json(const nlohmann::json& j, std::string_view what);

[[nodiscard]] nlohmann::json vec3_to_json(const Vec3& v);
/// Three finite numbers; throws std::invalid_argument naming `what`.
[[nodiscard]] Vec3 vec3_from_json(const nlohmann::json& j, std::string_view what);

/// {"shape": "sphere", "center_mm": [x,y,z], "radius_mm": r} | {"shape": "box", "T_frame_box":
/// pose, "half_extent_mm": [x,y,z]} | {"shape": "everywhere"}. The frame the region is in is
/// said by the caller (a correction file's camera frame, a ROI's camera or world frame).
[[nodiscard]] nlohmann::json region_to_json(const Region& region);
/// The spelling above; also the older spellings ("type" for "shape", "none" for "everywhere",
/// "T_camera_box" for "T_frame_box") so earlier files still load. Throws std::invalid_argument.
[[nodiscard]] Region region_from_json(const nlohmann::json& j, std::string_view what);

/// Throws std::invalid_argument unless `j` is an object whose keys are all in `known`; the
/// message names `where`, the key, and the keys that are known.
void check_known_keys(const nlohmann::json& j, const std::string& where, const std::vector<std::string>& known);

/// `v` as a T, refusing what nlohmann would convert silently: true to 1, 2.7 to 2, -1 to a
/// huge unsigned, an integer beyond T's range (undefined behaviour for 7.7e57, a fuzzer
/// finding). Throws std::invalid_argument naming `name`, the type only, never the value: a
/// value nested 100,000 deep would recurse to dump.
template <typename T>
[[nodiscard]] T json_value_as(const nlohmann::json& v, std::string_view name) {
    const auto wrong = [&](const std::string& wanted) {
        std::ostringstream m;
        m << '\'' << name << "' must be " << wanted << ", not "
          << (v.is_number() ? std::string("a number of another kind") : std::string("a JSON ") + v.type_name());
        return std::invalid_argument(m.str());
    };
    if constexpr (std::is_same_v<T, bool>) {
        if (!v.is_boolean()) throw wrong("true or false");
    } else if constexpr (std::is_integral_v<T>) {
        const bool fits = v.is_number_unsigned()  ? std::in_range<T>(v.get<std::uint64_t>())
                          : v.is_number_integer() ? std::in_range<T>(v.get<std::int64_t>())
                                                  : false;
        if (!fits)
            throw wrong("an integer from " + std::to_string(std::numeric_limits<T>::min()) + " to " +
                        std::to_string(std::numeric_limits<T>::max()));
    } else if constexpr (std::is_floating_point_v<T>) {
        if (!v.is_number()) throw wrong("a number");
    }
    try {
        return v.get<T>();
    } catch (const nlohmann::json::exception&) {
        throw std::invalid_argument("'" + std::string(name) + "' has the wrong type (" + v.type_name() + ")");
    }
}

/// A JSON object read key by key: `require` and `optional` take values, and `finish` (or the
/// destructor's check, when nothing threw) refuses any key that was never asked for.
class StrictObject {
public:
    /// Throws std::invalid_argument unless `j` is an object. `where` prefixes messages, e.g.
    /// "pipeline." so an error says "unknown key 'pipeline.strid'".
    StrictObject(const nlohmann::json& j, std::string where);

    [[nodiscard]] bool has(std::string_view key);
    /// The value at `key`, which must be there.
    [[nodiscard]] const nlohmann::json& require(std::string_view key);
    template <typename T>
    [[nodiscard]] T require_as(std::string_view key) {
        return convert<T>(require(key), key);
    }
    /// Overwrites `into` when `key` is there.
    template <typename T>
    void optional(std::string_view key, T& into) {
        if (has(key)) into = convert<T>(json_.at(std::string(key)), key);
    }
    /// Like optional(), and the value must lie in [lo, hi] (finite): refused naming the key.
    template <typename T>
    void optional(std::string_view key, T& into, T lo, T hi) {
        if (!has(key)) return;
        const T v = convert<T>(json_.at(std::string(key)), key);
        if (!(v >= lo && v <= hi))  // NaN fails too
        {
            std::ostringstream m;
            m << '\'' << name(key) << "' must be " << lo << " to " << hi << ", not " << v;
            throw std::invalid_argument(m.str());
        }
        into = v;
    }
    /// Marks keys as known without reading them (kept for older files, or read elsewhere).
    void allow(std::initializer_list<std::string_view> keys);
    /// Throws std::invalid_argument naming the first key that was not asked for.
    void finish() const;
    [[nodiscard]] std::string name(std::string_view key) const { return where_ + std::string(key); }

private:
    template <typename T>
    T convert(const nlohmann::json& v, std::string_view key) const {
        return json_value_as<T>(v, name(key));
    }
    const nlohmann::json& json_;
    std::string where_;
    std::vector<std::string> known_;
};

}  // namespace easyreg
