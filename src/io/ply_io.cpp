// PLY reading (ASCII and binary, either endianness) and binary PLY writing.
#include <bit>
#include <cstring>
#include <sstream>

#include "easyreg/io/file_util.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "surface_parsers.hpp"

namespace easyreg::detail {
namespace {

enum class Scalar { i8, u8, i16, u16, i32, u32, f32, f64 };

Scalar parse_scalar(const std::string& t, const std::string& where) {
    if (t == "char" || t == "int8") return Scalar::i8;
    if (t == "uchar" || t == "uint8") return Scalar::u8;
    if (t == "short" || t == "int16") return Scalar::i16;
    if (t == "ushort" || t == "uint16") return Scalar::u16;
    if (t == "int" || t == "int32") return Scalar::i32;
    if (t == "uint" || t == "uint32") return Scalar::u32;
    if (t == "float" || t == "float32") return Scalar::f32;
    if (t == "double" || t == "float64") return Scalar::f64;
    throw InputError(where + ": unknown PLY property type '" + t + "'");
}

std::size_t scalar_size(Scalar s) {
    switch (s) {
        case Scalar::i8: case Scalar::u8: return 1;
        case Scalar::i16: case Scalar::u16: return 2;
        case Scalar::i32: case Scalar::u32: case Scalar::f32: return 4;
        case Scalar::f64: return 8;
    }
    return 0;
}

struct Property {
    std::string name;
    Scalar type = Scalar::f32;
    bool is_list = false;
    Scalar count_type = Scalar::u8;
};

struct Element {
    std::string name;
    std::size_t count = 0;
    std::vector<Property> props;
};

enum class Format { ascii, binary_le, binary_be };

// Reads values one at a time from the body, in whichever encoding the header declared.
class BodyReader {
public:
    BodyReader(const std::vector<std::uint8_t>& bytes, std::size_t offset, Format format,
               std::string file)
        : bytes_(bytes), pos_(offset), format_(format), file_(std::move(file)) {
        if (format_ == Format::ascii)
            text_.str(std::string(bytes.begin() + static_cast<std::ptrdiff_t>(offset), bytes.end()));
    }

    double read(Scalar s, const std::string& what) {
        if (format_ == Format::ascii) {
            double v;
            if (!(text_ >> v)) throw InputError(file_ + ": truncated or malformed ASCII data at " + what);
            return v;
        }
        const std::size_t n = scalar_size(s);
        if (pos_ + n > bytes_.size())
            throw InputError(file_ + ": truncated: the file ends inside " + what + " (byte " +
                             std::to_string(bytes_.size()) + ")");
        std::uint8_t raw[8];
        std::memcpy(raw, bytes_.data() + pos_, n);
        pos_ += n;
        const bool little = format_ == Format::binary_le;
        if (little != (std::endian::native == std::endian::little)) std::reverse(raw, raw + n);
        switch (s) {
            case Scalar::i8: { std::int8_t v; std::memcpy(&v, raw, 1); return v; }
            case Scalar::u8: return raw[0];
            case Scalar::i16: { std::int16_t v; std::memcpy(&v, raw, 2); return v; }
            case Scalar::u16: { std::uint16_t v; std::memcpy(&v, raw, 2); return v; }
            case Scalar::i32: { std::int32_t v; std::memcpy(&v, raw, 4); return v; }
            case Scalar::u32: { std::uint32_t v; std::memcpy(&v, raw, 4); return v; }
            case Scalar::f32: { float v; std::memcpy(&v, raw, 4); return v; }
            case Scalar::f64: { double v; std::memcpy(&v, raw, 8); return v; }
        }
        return 0;
    }

private:
    const std::vector<std::uint8_t>& bytes_;
    std::size_t pos_;
    Format format_;
    std::string file_;
    std::istringstream text_;
};

/// The fewest body bytes one row of `e` can take: binary values have their size (a list at
/// least its count), ASCII values at least one character each.
std::size_t min_row_bytes(const Element& e, Format format) {
    std::size_t n = 0;
    for (const auto& p : e.props)
        n += format == Format::ascii ? 1 : scalar_size(p.is_list ? p.count_type : p.type);
    return n;
}

int index_of(const Element& e, const std::string& name) {
    for (std::size_t i = 0; i < e.props.size(); ++i)
        if (e.props[i].name == name) return static_cast<int>(i);
    return -1;
}

}  // namespace

SurfaceData parse_ply(const std::vector<std::uint8_t>& bytes, const std::string& file) {
    // Header: text lines up to and including "end_header\n".
    const std::string marker = "end_header";
    const std::string head(bytes.begin(), bytes.begin() + std::min<std::size_t>(bytes.size(), 65536));
    if (head.rfind("ply", 0) != 0) throw InputError(file + ": not a PLY file (no 'ply' magic)");
    const auto end = head.find(marker);
    if (end == std::string::npos) throw InputError(file + ": PLY header has no end_header");
    std::size_t body = head.find('\n', end);
    if (body == std::string::npos) throw InputError(file + ": truncated right after end_header");
    ++body;

    std::istringstream lines(head.substr(0, end));
    std::string line;
    Format format = Format::ascii;
    bool have_format = false;
    std::vector<Element> elements;
    while (std::getline(lines, line)) {
        std::istringstream ls(line);
        std::string kw;
        ls >> kw;
        if (kw == "format") {
            std::string f;
            ls >> f;
            if (f == "ascii") format = Format::ascii;
            else if (f == "binary_little_endian") format = Format::binary_le;
            else if (f == "binary_big_endian") format = Format::binary_be;
            else throw InputError(file + ": unknown PLY format '" + f + "'");
            have_format = true;
        } else if (kw == "element") {
            Element e;
            long long count = -1;
            ls >> e.name >> count;
            if (count < 0) throw InputError(file + ": bad element line '" + line + "'");
            e.count = static_cast<std::size_t>(count);
            elements.push_back(e);
        } else if (kw == "property") {
            if (elements.empty()) throw InputError(file + ": property before any element");
            Property p;
            std::string t;
            ls >> t;
            if (t == "list") {
                std::string ct, it;
                ls >> ct >> it >> p.name;
                p.is_list = true;
                p.count_type = parse_scalar(ct, file);
                p.type = parse_scalar(it, file);
            } else {
                ls >> p.name;
                p.type = parse_scalar(t, file);
            }
            elements.back().props.push_back(p);
        }
    }
    if (!have_format) throw InputError(file + ": PLY header has no format line");

    // Claimed counts are checked against the bytes there before anything is sized from them:
    // a 200-byte header claiming 10^12 vertices is damage, not a reason to allocate 24 TB.
    const std::size_t body_bytes = bytes.size() - body;
    for (const auto& e : elements) {
        const std::size_t row = min_row_bytes(e, format);
        if (row > 0 && e.count > body_bytes / row)
            throw InputError(file + ": the header claims " + std::to_string(e.count) + " " + e.name +
                             " rows (at least " + std::to_string(row) + " bytes each) but the data is " +
                             std::to_string(body_bytes) + " bytes: truncated or damaged");
    }

    SurfaceData out;
    BodyReader reader(bytes, body, format, file);
    for (const auto& e : elements) {
        const bool is_vertex = e.name == "vertex";
        const bool is_face = e.name == "face";
        const int ix = index_of(e, "x"), iy = index_of(e, "y"), iz = index_of(e, "z");
        const int inx = index_of(e, "nx"), iny = index_of(e, "ny"), inz = index_of(e, "nz");
        int ifc = index_of(e, "vertex_indices");
        if (ifc < 0) ifc = index_of(e, "vertex_index");
        if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
            throw InputError(file + ": vertex element lacks x, y or z");
        if (e.props.empty()) continue;  // rows without properties hold no data: nothing to loop over
        const bool normals = is_vertex && inx >= 0 && iny >= 0 && inz >= 0;
        if (is_vertex) {
            out.cloud.points.reserve(e.count);
            if (normals) out.cloud.normals.reserve(e.count);
        }
        std::vector<double> vals(e.props.size());
        std::vector<int> poly;
        for (std::size_t r = 0; r < e.count; ++r) {
            const std::string what = e.name + " " + std::to_string(r) + " of " + std::to_string(e.count);
            for (std::size_t p = 0; p < e.props.size(); ++p) {
                const auto& prop = e.props[p];
                if (!prop.is_list) {
                    vals[p] = reader.read(prop.type, what);
                    continue;
                }
                const double n = reader.read(prop.count_type, what);
                // Written so that NaN fails too (a float count type can carry one; its casts are undefined).
                if (!(n >= 0 && n <= 1e6)) throw InputError(file + ": implausible list length in " + what);
                const bool keep = is_face && static_cast<int>(p) == ifc;
                if (keep) poly.resize(static_cast<std::size_t>(n));
                for (int k = 0; k < static_cast<int>(n); ++k) {
                    const double v = reader.read(prop.type, what);
                    // Range-checked before the cast (a float index of 1e30 or NaN is undefined as int).
                    if (keep && !(v >= -2147483648.0 && v <= 2147483647.0))
                        throw InputError(file + ": vertex index " + std::to_string(v) + " out of range in " + what);
                    if (keep) poly[k] = static_cast<int>(v);
                }
                if (keep)
                    for (std::size_t k = 2; k < poly.size(); ++k)
                        out.mesh.faces.emplace_back(poly[0], poly[k - 1], poly[k]);
            }
            if (is_vertex) {
                out.cloud.points.emplace_back(vals[ix], vals[iy], vals[iz]);
                if (normals) out.cloud.normals.emplace_back(vals[inx], vals[iny], vals[inz]);
            }
        }
    }
    out.mesh.vertices = out.cloud.points;
    return out;
}

}  // namespace easyreg::detail

namespace easyreg {

void write_point_cloud_ply(const std::filesystem::path& path, const PointCloud& cloud,
                           const std::string& comment) {
    static_assert(std::endian::native == std::endian::little, "PLY writer assumes little endian");
    const bool normals = cloud.has_normals();
    write_file_atomically(path, [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\n";
        if (!comment.empty()) out << "comment " << comment << "\n";
        out << "element vertex " << cloud.size() << "\n"
            << "property float x\nproperty float y\nproperty float z\n";
        if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
        out << "end_header\n";
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            const Eigen::Vector3f p = cloud.points[i].cast<float>();
            out.write(reinterpret_cast<const char*>(p.data()), 12);
            if (normals) {
                const Eigen::Vector3f n = cloud.normals[i].cast<float>();
                out.write(reinterpret_cast<const char*>(n.data()), 12);
            }
        }
    });
}

PointCloud read_point_cloud_ply(const std::filesystem::path& path) {
    return detail::parse_ply(read_file_bytes(path), path.string()).cloud;
}

}  // namespace easyreg
