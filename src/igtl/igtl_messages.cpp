#include "igtl_messages.hpp"

#include <igtlPolyDataMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>

#include <cstring>

namespace easyreg::igtl::detail {
namespace {

void stamp(::igtl::MessageBase* m, Stamp s) {
    const std::int64_t ticks = std::max<std::int64_t>(0, s.host_ticks);
    const auto sec = static_cast<unsigned int>(ticks / 10'000'000);
    const double frac = static_cast<double>(ticks % 10'000'000) / 1e7;
    // OpenIGTLink's fraction is a 32-bit binary fraction of a second.
    m->SetTimeStamp(sec, static_cast<unsigned int>(frac * 4294967296.0));
}

Bytes packed(::igtl::MessageBase* m) {
    m->Pack();
    const auto* p = static_cast<const std::uint8_t*>(m->GetPackPointer());
    return Bytes(p, p + m->GetPackSize());
}

}  // namespace

Bytes transform_message(const std::string& device, const Pose& T, Stamp s) {
    auto m = ::igtl::TransformMessage::New();
    m->SetDeviceName(device.c_str());
    ::igtl::Matrix4x4 M;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) M[r][c] = static_cast<float>(T.matrix()(r, c));
    m->SetMatrix(M);
    stamp(m, s);
    return packed(m);
}

Bytes string_message(const std::string& device, const std::string& text, Stamp s) {
    auto m = ::igtl::StringMessage::New();
    m->SetDeviceName(device.c_str());
    m->SetEncoding(3);  // US-ASCII (IANA 3): our JSON escapes everything else
    m->SetString(text.c_str());
    stamp(m, s);
    return packed(m);
}

Bytes status_message(const std::string& device, int code, const std::string& error_name, const std::string& text, Stamp s) {
    auto m = ::igtl::StatusMessage::New();
    m->SetDeviceName(device.c_str());
    m->SetCode(code);
    m->SetSubCode(0);
    m->SetErrorName(error_name.substr(0, 19).c_str());  // the field holds 20 bytes with its NUL
    m->SetStatusString(text.c_str());
    stamp(m, s);
    return packed(m);
}

Bytes polydata_message(const std::string& device, const std::vector<Vec3>& points, Stamp s) {
    auto m = ::igtl::PolyDataMessage::New();
    m->SetDeviceName(device.c_str());
    auto pts = ::igtl::PolyDataPointArray::New();
    auto verts = ::igtl::PolyDataCellArray::New();
    for (std::size_t i = 0; i < points.size(); ++i) {
        pts->AddPoint(static_cast<float>(points[i].x()), static_cast<float>(points[i].y()), static_cast<float>(points[i].z()));
        igtlUint32 id = static_cast<igtlUint32>(i);
        verts->AddCell(1, &id);
    }
    m->SetPoints(pts);
    m->SetVertices(verts);
    stamp(m, s);
    return packed(m);
}

}  // namespace easyreg::igtl::detail
