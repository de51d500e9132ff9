#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/image_io.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "easyreg/io/byte_io.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/io/mesh_io.hpp"

namespace easyreg {
namespace {

constexpr std::uint8_t kKindTable = 1;
constexpr std::uint8_t kKindPinhole = 2;
constexpr std::uint8_t kKindFisheye = 3;
constexpr char kEcamMagic[4] = {'E', 'C', 'A', 'M'};
constexpr std::uint16_t kEcamVersion = 1;

std::vector<Eigen::Vector3f> parse_npy_rays(const std::vector<std::uint8_t>& b,
                                            const std::string& file, int& width, int& height) {
    if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0)
        throw InputError(file + ": not a .npy file (bad magic)");
    const int major = b[6];
    std::size_t header_len, header_start;
    if (major == 1) {
        header_len = b[8] | (b[9] << 8);
        header_start = 10;
    } else if (major == 2 || major == 3) {
        if (b.size() < 12) throw InputError(file + ": truncated .npy header");
        header_len = b[8] | (b[9] << 8) | (b[10] << 16) | (static_cast<std::size_t>(b[11]) << 24);
        header_start = 12;
    } else {
        throw InputError(file + ": unsupported .npy version " + std::to_string(major));
    }
    if (header_start + header_len > b.size()) throw InputError(file + ": truncated .npy header");
    // A plain array's header is about a hundred bytes; std::regex below recurses per character.
    if (header_len > 16384)
        throw InputError(file + ": .npy header of " + std::to_string(header_len) + " bytes is implausible for a ray table");
    const std::string header(b.begin() + header_start, b.begin() + header_start + header_len);
    std::smatch m;
    if (!std::regex_search(header, m, std::regex("'descr':\\s*'([<>|=]?)([fi])(\\d)'")))
        throw InputError(file + ": .npy header has no dtype I understand: " + header);
    const char endian = m[1].str().empty() ? '=' : m[1].str()[0];
    const int elem = std::stoi(m[3]);
    if (m[2] != "f" || (elem != 4 && elem != 8) || endian == '>')
        throw InputError(file + ": unit-ray table must be little-endian float32 or float64, got '" +
                         m[0].str() + "'");
    if (header.find("'fortran_order': True") != std::string::npos)
        throw InputError(file + ": Fortran-ordered .npy arrays are not supported");
    if (!std::regex_search(header, m, std::regex("'shape':\\s*\\(([^)]*)\\)")))
        throw InputError(file + ": .npy header has no shape");
    std::vector<long long> shape;
    const std::string dims = m[1];
    const std::regex number("\\d+");
    // Every dimension is bounded before anything is computed or sized from it.
    const long long max_n = static_cast<long long>(kMaxCameraSide) * kMaxCameraSide;
    for (std::sregex_iterator it(dims.begin(), dims.end(), number), end; it != end; ++it) {
        if (it->str().size() > 9 || std::stoll(it->str()) > max_n)
            throw InputError(file + ": unit-ray table shape (" + dims + ") is implausibly large (at most " +
                             std::to_string(kMaxCameraSide) + "x" + std::to_string(kMaxCameraSide) + " pixels)");
        shape.push_back(std::stoll(it->str()));
    }
    long long n = 0;
    if (shape.size() == 2 && shape[1] == 3) {
        n = shape[0];
        const auto side = static_cast<long long>(std::llround(std::sqrt(static_cast<double>(n))));
        if (side * side != n)
            throw InputError(file + ": a (N, 3) unit-ray table must be square; N = " + std::to_string(n));
        width = height = static_cast<int>(side);
    } else if (shape.size() == 3 && shape[2] == 3) {
        if (shape[0] > kMaxCameraSide || shape[1] > kMaxCameraSide)
            throw InputError(file + ": unit-ray table shape (" + dims + ") is larger than " +
                             std::to_string(kMaxCameraSide) + " on a side");
        height = static_cast<int>(shape[0]);
        width = static_cast<int>(shape[1]);
        n = static_cast<long long>(width) * height;
    } else {
        throw InputError(file + ": unit-ray table shape must be (N, 3) or (H, W, 3), got (" + dims + ")");
    }
    const std::size_t data_start = header_start + header_len;
    const std::size_t need = static_cast<std::size_t>(n) * 3 * elem;
    if (b.size() - data_start < need)
        throw InputError(file + ": truncated: the table needs " + std::to_string(need) +
                         " data bytes, the file has " + std::to_string(b.size() - data_start));
    std::vector<Eigen::Vector3f> rays(static_cast<std::size_t>(n));
    const std::uint8_t* p = b.data() + data_start;
    for (long long i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            if (elem == 4) {
                float v;
                std::memcpy(&v, p + (i * 3 + c) * 4, 4);
                rays[i][c] = v;
            } else {
                double v;
                std::memcpy(&v, p + (i * 3 + c) * 8, 8);
                rays[i][c] = static_cast<float>(v);
            }
        }
    return rays;
}

std::unique_ptr<CameraModel> camera_from_json(const std::filesystem::path& path) {
    const auto bytes = read_file_bytes(path);
    const nlohmann::json j =
        parse_json(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
    try {
        const std::string model = j.at("model").get<std::string>();
        if (model == "unit_ray_table") {
            std::filesystem::path rays = j.at("rays_npy").get<std::string>();
            if (rays.is_relative()) rays = path.parent_path() / rays;
            return load_unit_ray_table_npy(rays);
        }
        if (model != "pinhole")
            throw InputError(path.string() + ": unknown camera model '" + model +
                             "' (expected pinhole or unit_ray_table)");
        // Sizes are read as numbers and range-checked first: converting 1e300 to int is undefined.
        auto side = [&](const char* key) {
            const double v = j.at(key).get<double>();
            if (!(v >= 1 && v <= kMaxCameraSide) || v != std::floor(v))
                throw InputError(path.string() + ": " + key + " must be a whole number from 1 to " +
                                 std::to_string(kMaxCameraSide));
            return static_cast<int>(v);
        };
        PinholeIntrinsics k;
        k.width = side("width");
        k.height = side("height");
        k.fx = j.at("fx");
        k.fy = j.at("fy");
        k.cx = j.at("cx");
        k.cy = j.at("cy");
        const auto d = j.value("distortion", std::vector<double>{});
        if (d.size() > 5) throw InputError(path.string() + ": distortion has more than 5 terms");
        for (std::size_t i = 0; i < d.size(); ++i) k.distortion[i] = d[i];
        return std::make_unique<PinholeCamera>(k);
    } catch (const nlohmann::json::exception& e) {
        throw InputError(path.string() + ": camera JSON: " + e.what());
    } catch (const std::invalid_argument& e) {
        throw InputError(path.string() + ": " + e.what());
    }
}

}  // namespace

std::unique_ptr<UnitRayTableCamera> load_unit_ray_table_npy(const std::filesystem::path& path) {
    int w = 0, h = 0;
    auto rays = parse_npy_rays(read_file_bytes(path), path.string(), w, h);
    try {
        return std::make_unique<UnitRayTableCamera>(w, h, std::move(rays));
    } catch (const std::invalid_argument& e) {
        throw InputError(path.string() + ": " + e.what());
    }
}

namespace {

// The fields pinhole and fisheye blocks share: kind, size, focal lengths, principal point.
template <typename Lens>
void write_lens(detail::ByteWriter& w, std::uint8_t kind, const Lens& k) {
    w.put(kind);
    w.put(static_cast<std::uint16_t>(k.width));
    w.put(static_cast<std::uint16_t>(k.height));
    for (double v : {k.fx, k.fy, k.cx, k.cy}) w.put(v);
}

template <typename Lens>
Lens read_lens(detail::ByteReader& r, int width, int height) {
    Lens k;
    k.width = width;
    k.height = height;
    k.fx = r.get<double>("fx");
    k.fy = r.get<double>("fy");
    k.cx = r.get<double>("cx");
    k.cy = r.get<double>("cy");
    return k;
}

}  // namespace

std::vector<std::uint8_t> serialize_camera(const CameraModel& camera) {
    detail::ByteWriter w;
    if (const auto* pin = dynamic_cast<const PinholeCamera*>(&camera)) {
        write_lens(w, kKindPinhole, pin->intrinsics());
        for (double v : pin->intrinsics().distortion) w.put(v);
    } else if (const auto* fe = dynamic_cast<const FisheyeCamera*>(&camera)) {
        write_lens(w, kKindFisheye, fe->intrinsics());
        for (double v : fe->intrinsics().k) w.put(v);
    } else {
        w.put(kKindTable);
        w.put(static_cast<std::uint16_t>(camera.width()));
        w.put(static_cast<std::uint16_t>(camera.height()));
        for (const auto& r : camera.pixel_rays()) w.put_bytes(r.data(), 12);
    }
    return std::move(w.bytes());
}

std::unique_ptr<CameraModel> deserialize_camera(const std::uint8_t* data, std::size_t size,
                                                const std::string& context, std::size_t* consumed) {
    detail::ByteReader r(data, size, context);
    const auto kind = r.get<std::uint8_t>("camera kind");
    const int width = r.get<std::uint16_t>("camera width");
    const int height = r.get<std::uint16_t>("camera height");
    std::unique_ptr<CameraModel> cam;
    try {
        if (kind == kKindPinhole) {
            auto k = read_lens<PinholeIntrinsics>(r, width, height);
            for (double& d : k.distortion) d = r.get<double>("distortion");
            cam = std::make_unique<PinholeCamera>(k);
        } else if (kind == kKindFisheye) {
            auto k = read_lens<FisheyeIntrinsics>(r, width, height);
            for (double& d : k.k) d = r.get<double>("fisheye coefficient");
            cam = std::make_unique<FisheyeCamera>(k);
        } else if (kind == kKindTable) {
            // The claimed size is checked against the bytes there before the table is sized.
            const std::size_t n = static_cast<std::size_t>(width) * height;
            if (n * 12 > r.remaining())
                throw InputError(context + ": the camera block claims a " + std::to_string(width) + "x" +
                                 std::to_string(height) + " unit-ray table (" + std::to_string(n * 12) +
                                 " bytes) but holds " + std::to_string(r.remaining()));
            std::vector<Eigen::Vector3f> rays(n);
            r.get_bytes(rays.data(), rays.size() * 12, "unit-ray table");
            cam = std::make_unique<UnitRayTableCamera>(width, height, std::move(rays));
        } else {
            throw InputError(context + ": unknown camera kind " + std::to_string(kind));
        }
    } catch (const std::invalid_argument& e) {
        throw InputError(context + ": " + e.what());
    }
    if (consumed) *consumed = r.position();
    return cam;
}

void save_camera_ecam(const std::filesystem::path& path, const CameraModel& camera) {
    const auto block = serialize_camera(camera);
    detail::ByteWriter w;
    w.put_bytes(kEcamMagic, 4);
    w.put(kEcamVersion);
    w.put(static_cast<std::uint32_t>(block.size()));
    w.put_bytes(block.data(), block.size());
    const std::uint32_t crc = detail::crc32(w.bytes().data(), w.bytes().size());
    w.put(crc);
    write_file_atomically(path, [&](std::ostream& out) {
        out.write(reinterpret_cast<const char*>(w.bytes().data()),
                  static_cast<std::streamsize>(w.bytes().size()));
    });
}

void save_camera_json(const std::filesystem::path& path, const PinholeCamera& camera) {
    const auto& k = camera.intrinsics();
    nlohmann::json j = {{"model", "pinhole"}, {"width", k.width}, {"height", k.height},
                        {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
                        {"distortion", k.distortion}};
    write_file_atomically(path, [&](std::ostream& out) { out << dump_json(j, 2) << "\n"; });
}

std::unique_ptr<CameraModel> load_camera(const std::filesystem::path& path) {
    const std::string ext = lower_extension(path);
    if (ext == ".npy") return load_unit_ray_table_npy(path);
    if (ext == ".json") return camera_from_json(path);
    if (ext == ".yaml" || ext == ".yml") {
        try {
            return read_camera_model_yaml(path);
        } catch (const std::invalid_argument& e) {
            throw InputError(path.string() + ": " + e.what());
        }
    }
    if (ext != ".ecam")
        throw InputError(path.string() + ": unknown camera file type '" + ext +
                         "' (expected .npy, .json, .yaml (calibrate intrinsics) or .ecam)");
    const auto b = read_file_bytes(path);
    detail::ByteReader r(b.data(), b.size(), path.string());
    char magic[4];
    r.get_bytes(magic, 4, "magic");
    if (std::memcmp(magic, kEcamMagic, 4) != 0) throw InputError(path.string() + ": not an .ecam file");
    const auto version = r.get<std::uint16_t>("version");
    if (version != kEcamVersion)
        throw InputError(path.string() + ": .ecam version " + std::to_string(version) + " is not supported");
    const auto len = r.get<std::uint32_t>("block length");
    if (len > r.remaining()) throw InputError(path.string() + ": truncated camera block");
    const std::size_t block_at = r.position();
    std::vector<std::uint8_t> skip(len);
    r.get_bytes(skip.data(), len, "camera block");
    const auto crc = r.get<std::uint32_t>("CRC");
    if (crc != detail::crc32(b.data(), block_at + len))
        throw InputError(path.string() + ": CRC mismatch: the file is damaged");
    return deserialize_camera(b.data() + block_at, len, path.string());
}

}  // namespace easyreg
