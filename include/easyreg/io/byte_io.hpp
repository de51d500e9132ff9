#pragma once
// Little-endian byte packing for the file formats and the wire protocol (io and protocol share it).
// The reader is bounds-checked and throws InputError naming what it was reading.
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Geometry>

#include "easyreg/io/mesh_io.hpp"  // InputError

namespace easyreg::detail {

static_assert(std::endian::native == std::endian::little, "EasyREG's formats are little-endian");

class ByteWriter {
public:
    template <typename T>
    void put(T value) {
        static_assert(std::is_trivially_copyable_v<T>);
        put_bytes(&value, sizeof(T));
    }
    void put_bytes(const void* data, std::size_t n) {
        if (n == 0) return;
        const std::size_t at = bytes_.size();
        bytes_.resize(at + n);
        std::memcpy(bytes_.data() + at, data, n);
    }
    [[nodiscard]] std::vector<std::uint8_t>& bytes() { return bytes_; }

private:
    std::vector<std::uint8_t> bytes_;
};

class ByteReader {
public:
    ByteReader(const std::uint8_t* data, std::size_t size, std::string context)
        : data_(data), size_(size), context_(std::move(context)) {}

    template <typename T>
    T get(const char* what) {
        static_assert(std::is_trivially_copyable_v<T>);
        T value;
        get_bytes(&value, sizeof(T), what);
        return value;
    }
    void get_bytes(void* out, std::size_t n, const char* what) {
        if (n == 0) return;  // memcpy from or to a null pointer is undefined even for 0 bytes
        if (n > size_ - pos_)
            throw InputError(context_ + ": truncated while reading " + what + " (needs " +
                             std::to_string(n) + " bytes at offset " + std::to_string(pos_) +
                             ", " + std::to_string(size_ - pos_) + " left)");
        std::memcpy(out, data_ + pos_, n);
        pos_ += n;
    }
    [[nodiscard]] std::size_t position() const { return pos_; }
    [[nodiscard]] std::size_t remaining() const { return size_ - pos_; }
    [[nodiscard]] const std::string& context() const { return context_; }

private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t pos_ = 0;
    std::string context_;
};

std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc = 0);

/// A pose as recordings and the wire protocol carry it: rows 0-2 of the 4x4 matrix, 12 f64,
/// row-major, mm.
inline void put_pose_rows(ByteWriter& w, const Eigen::Isometry3d& T) {
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) w.put(T.matrix()(r, c));
}

inline Eigen::Isometry3d get_pose_rows(ByteReader& r, const char* what) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 4; ++c) T.matrix()(i, c) = r.get<double>(what);
    return T;
}

}  // namespace easyreg::detail
