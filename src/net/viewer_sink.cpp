#include "easyreg/net/viewer_sink.hpp"

#include "easyreg/net/headset_sink.hpp"

namespace easyreg::net {

void ViewerSink::on_frame(const session::SessionFrame& f) {
    if (f.result) broadcast_(pose_message(f));
}

void ViewerSink::on_status(const session::StatusEvent& status, std::uint64_t /*connection*/) {
    broadcast_(StatusMessage{session::status_to_json(status)});
}

}  // namespace easyreg::net
