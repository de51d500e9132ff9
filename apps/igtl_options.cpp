#include "igtl_options.hpp"

#include <spdlog/spdlog.h>

#include "easyreg/net/socket.hpp"

namespace easyreg::cli {

void add_igtl_options(CLI::App& cmd, IgtlArgs& a) {
    cmd.add_option("--igtl-port", a.port, "serve the poses to OpenIGTLink clients (3D Slicer) on this port, e.g. 18944 "
                                         "(docs/slicer.md)")->check(CLI::Range(0, 65535));
    cmd.add_option("--igtl-bind", a.bind, "address the OpenIGTLink server listens on; beyond loopback anyone on that network "
                                         "can read the poses (OpenIGTLink has no authentication)")->capture_default_str();
    cmd.add_option("--igtl-scene-hz", a.scene_hz, "rate of the SceneCloud POLYDATA (0: never)")
        ->capture_default_str()->check(CLI::Range(0.0, 45.0));
}

std::shared_ptr<igtl::IgtlSink> attach_igtl(session::SessionCore& core, const IgtlArgs& a, const PointCloud& model) {
    if (!a.enabled()) return nullptr;
    igtl::IgtlParams p;
    p.bind = a.bind;
    p.port = a.port;
    p.scene_hz = a.scene_hz;
    std::shared_ptr<igtl::IgtlSink> sink;
    try {
        sink = std::make_shared<igtl::IgtlSink>(p, model);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string("--igtl-port: ") + e.what());
    }
    if (!net::detail::is_loopback(a.bind))
        spdlog::warn("OpenIGTLink listens on {}:{}: it has no authentication, so anyone who can reach that address can "
                     "read the poses (EasyREG accepts no commands over it)", a.bind, sink->port());
    else
        spdlog::info("OpenIGTLink on {}:{} (3D Slicer: OpenIGTLinkIF, client to this port)", a.bind, sink->port());
    // Packing runs on the sink's own thread; each client has its own send queue behind it.
    core.add_sink(sink, {"openigtlink", 8});
    return sink;
}

}  // namespace easyreg::cli
