// PCD point clouds (ASCII, binary and binary_compressed), read by our own parser: PCL's
// reader sizes its buffers from the header's claims and crashed (a null read) on a file the
// fuzzer made from a valid seed, so bytes from a user never reach it. Only x, y, z and, when
// present, normal_x, normal_y, normal_z are kept.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <sstream>

#include "easyreg/io/mesh_io.hpp"
#include "surface_parsers.hpp"

namespace easyreg::detail {
namespace {

struct Field {
    std::string name;
    char type = 'F';        // F float, I signed, U unsigned
    std::size_t size = 4;   // bytes per value
    std::size_t count = 1;  // values per point
    std::size_t offset = 0; // bytes from the point's start (binary) or values (ASCII)
};

struct Header {
    std::vector<Field> fields;
    std::size_t point_size = 0;  // bytes of one point in binary data
    std::size_t values = 0;      // numbers per point in ASCII data
    std::size_t points = 0;
    std::string data;            // ascii, binary, binary_compressed
    std::size_t body = 0;        // offset of the data in the file
};

unsigned long long count_of(const std::string& t, const std::string& kw, const std::string& file) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(file + ": PCD " + kw + " has '" + t + "', not a count");
    if (t.size() > 12) throw InputError(file + ": PCD " + kw + " " + t + " is implausibly large");
    return std::stoull(t);
}

// Every claim is checked against the bytes there before anything is sized from it.
Header parse_header(const std::vector<std::uint8_t>& bytes, const std::string& file) {
    Header h;
    std::vector<std::string> names, types;
    std::vector<unsigned long long> sizes, counts;
    unsigned long long width = 0, height = 1, points = 0;
    bool have_points = false;
    std::size_t pos = 0;
    while (pos < bytes.size()) {
        const auto* nl = static_cast<const std::uint8_t*>(std::memchr(bytes.data() + pos, '\n', bytes.size() - pos));
        const std::size_t end = nl ? static_cast<std::size_t>(nl - bytes.data()) : bytes.size();
        std::istringstream ls(std::string(bytes.begin() + static_cast<std::ptrdiff_t>(pos),
                                          bytes.begin() + static_cast<std::ptrdiff_t>(end)));
        pos = end + 1;
        std::string kw, t;
        ls >> kw;
        if (kw.empty() || kw[0] == '#') continue;
        std::vector<std::string> words;
        while (ls >> t) words.push_back(t);
        auto counts_of = [&](std::vector<unsigned long long>& into) {
            into.clear();
            for (const auto& w : words) into.push_back(count_of(w, kw, file));
        };
        auto one = [&]() {
            if (words.size() != 1) throw InputError(file + ": PCD " + kw + " must be one count");
            return count_of(words[0], kw, file);
        };
        if (kw == "FIELDS") names = words;
        else if (kw == "SIZE") counts_of(sizes);
        else if (kw == "TYPE") types = words;
        else if (kw == "COUNT") counts_of(counts);
        else if (kw == "WIDTH") width = one();
        else if (kw == "HEIGHT") height = one();
        else if (kw == "POINTS") points = one(), have_points = true;
        else if (kw == "DATA") {
            h.data = words.empty() ? "" : words[0];
            h.body = std::min(pos, bytes.size());
            break;
        }
    }
    if (h.data.empty()) throw InputError(file + ": not a PCD file (no DATA line)");
    if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        throw InputError(file + ": unknown PCD DATA '" + h.data + "' (ascii, binary, binary_compressed)");
    if (names.empty() || sizes.size() != names.size() || types.size() != names.size() ||
        (!counts.empty() && counts.size() != names.size()))
        throw InputError(file + ": PCD header's FIELDS, SIZE, TYPE and COUNT do not match");
    if (width > (1ull << 32) || height > (1ull << 32) || points > (1ull << 32))
        throw InputError(file + ": PCD header claims an implausible size (WIDTH " + std::to_string(width) + ", HEIGHT " +
                         std::to_string(height) + ", POINTS " + std::to_string(points) + ")");
    if (!have_points) points = width * height;
    if (width * height != points)
        throw InputError(file + ": PCD WIDTH x HEIGHT (" + std::to_string(width) + " x " + std::to_string(height) +
                         ") is not POINTS (" + std::to_string(points) + ")");
    h.points = static_cast<std::size_t>(points);
    for (std::size_t i = 0; i < names.size(); ++i) {
        Field f;
        f.name = names[i];
        f.type = types[i].size() == 1 ? types[i][0] : '?';
        f.size = static_cast<std::size_t>(sizes[i]);
        f.count = counts.empty() ? 1 : static_cast<std::size_t>(counts[i]);
        const bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                        ((f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
        if (!ok || f.count < 1 || f.count > 4096)
            throw InputError(file + ": PCD field '" + f.name + "' has TYPE " + types[i] + " SIZE " + std::to_string(f.size) +
                             " COUNT " + std::to_string(f.count) + " (F 4/8, I or U 1/2/4/8; counts 1 to 4096)");
        f.offset = h.data == "ascii" ? h.values : h.point_size;
        h.point_size += f.size * f.count;
        h.values += f.count;
        h.fields.push_back(f);
    }
    const std::size_t body = bytes.size() - h.body;
    // ASCII: at least two characters per number (a digit and a separator).
    const std::size_t least = h.data == "ascii" ? 2 * h.values : h.data == "binary" ? h.point_size : 0;
    if (least > 0 && h.points > body / least)
        throw InputError(file + ": the PCD header claims " + std::to_string(h.points) + " points (" + std::to_string(least) +
                         " bytes each at least) but the data is " + std::to_string(body) + " bytes: truncated or damaged");
    return h;
}

/// liblzf's format, which PCD's binary_compressed uses; every run is bounds-checked.
std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* in, std::size_t n, std::size_t out_size,
                                         const std::string& file) {
    std::vector<std::uint8_t> out(out_size);
    std::size_t ip = 0, op = 0;
    const auto bad = [&] { return InputError(file + ": PCD compressed data is damaged (at byte " + std::to_string(ip) + ")"); };
    while (ip < n) {
        std::size_t ctrl = in[ip++];
        if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
            const std::size_t len = ctrl + 1;
            if (len > n - ip || len > out_size - op) throw bad();
            std::memcpy(out.data() + op, in + ip, len);
            ip += len;
            op += len;
            continue;
        }
        std::size_t len = ctrl >> 5;  // a back reference
        if (len == 7) {
            if (ip >= n) throw bad();
            len += in[ip++];
        }
        if (ip >= n) throw bad();
        const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
        len += 2;
        if (back > op || len > out_size - op) throw bad();
        for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
    if (op != out_size) throw bad();
    return out;
}

double value_at(const std::uint8_t* p, const Field& f) {
    auto get = [&](auto v) {
        std::memcpy(&v, p, sizeof v);
        return static_cast<double>(v);
    };
    if (f.type == 'F') return f.size == 4 ? get(float{}) : get(double{});
    if (f.type == 'I')
        switch (f.size) {
            case 1: return get(std::int8_t{});
            case 2: return get(std::int16_t{});
            case 4: return get(std::int32_t{});
            default: return get(std::int64_t{});
        }
    switch (f.size) {
        case 1: return get(std::uint8_t{});
        case 2: return get(std::uint16_t{});
        case 4: return get(std::uint32_t{});
        default: return get(std::uint64_t{});
    }
}

int field_index(const Header& h, const char* name) {
    for (std::size_t i = 0; i < h.fields.size(); ++i)
        if (h.fields[i].name == name) return static_cast<int>(i);
    return -1;
}

}  // namespace

SurfaceData read_pcd(const std::vector<std::uint8_t>& bytes, const std::string& file) {
    const Header h = parse_header(bytes, file);
    const int ix = field_index(h, "x"), iy = field_index(h, "y"), iz = field_index(h, "z");
    if (ix < 0 || iy < 0 || iz < 0) throw InputError(file + ": PCD has no x, y and z fields");
    const int nx = field_index(h, "normal_x"), ny = field_index(h, "normal_y"), nz = field_index(h, "normal_z");
    const bool normals = nx >= 0 && ny >= 0 && nz >= 0;
    // get(point, field): the field's first value of that point.
    std::vector<double> ascii;
    std::vector<std::uint8_t> unpacked;
    const std::uint8_t* body = bytes.data() + h.body;
    std::function<double(std::size_t, int)> get;
    if (h.data == "ascii") {
        const std::string text(bytes.begin() + static_cast<std::ptrdiff_t>(h.body), bytes.end());
        const char* s = text.c_str();
        ascii.reserve(h.points * h.values);
        while (ascii.size() < h.points * h.values) {
            char* end = nullptr;
            const double v = std::strtod(s, &end);  // takes "nan", as PCL writes an empty point
            if (end == s) {
                while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') ++s;
                if (*s == '\0') throw InputError(file + ": PCD data ends after " + std::to_string(ascii.size()) + " of " +
                                                 std::to_string(h.points * h.values) + " numbers (truncated)");
                throw InputError(file + ": PCD data has '" + std::string(s, strnlen(s, 20)) + "', not a number");
            }
            ascii.push_back(v);
            s = end;
        }
        get = [&](std::size_t i, int f) { return ascii[i * h.values + h.fields[f].offset]; };
    } else if (h.data == "binary") {
        get = [&](std::size_t i, int f) { return value_at(body + i * h.point_size + h.fields[f].offset, h.fields[f]); };
    } else {
        const std::size_t n = bytes.size() - h.body;
        std::uint32_t sz[2] = {0, 0};
        if (n < 8) throw InputError(file + ": PCD compressed data is truncated");
        std::memcpy(sz, body, 8);
        // LZF expands at most about 100-fold: a larger claim is damage, not a reason to allocate.
        if (sz[0] > n - 8 || static_cast<unsigned long long>(sz[1]) != static_cast<unsigned long long>(h.points) * h.point_size ||
            sz[1] > 128ull * sz[0] + 4096)
            throw InputError(file + ": PCD compressed block claims " + std::to_string(sz[0]) + " -> " + std::to_string(sz[1]) +
                             " bytes for " + std::to_string(h.points) + " points; the file holds " + std::to_string(n - 8));
        unpacked = lzf_decompress(body + 8, sz[0], sz[1], file);
        // Compressed data is stored field by field: all points' x, then all y, ...
        get = [&](std::size_t i, int f) {
            const Field& fd = h.fields[f];
            return value_at(unpacked.data() + h.points * fd.offset + i * fd.size * fd.count, fd);
        };
    }
    SurfaceData out;
    out.cloud.points.reserve(h.points);
    if (normals) out.cloud.normals.reserve(h.points);
    for (std::size_t i = 0; i < h.points; ++i) {
        out.cloud.points.emplace_back(get(i, ix), get(i, iy), get(i, iz));
        if (normals) out.cloud.normals.emplace_back(get(i, nx), get(i, ny), get(i, nz));
    }
    return out;
}

}  // namespace easyreg::detail
