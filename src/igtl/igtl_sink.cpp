#include "easyreg/igtl/igtl_sink.hpp"

#include <fcntl.h>
#include <igtlStatusMessage.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/net/socket.hpp"
#include "igtl_messages.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::igtl {

using detail::Bytes;
using net::detail::Fd;
namespace {

/// A packed message, shared by every client's queue. The model and STATUS are never dropped
/// for a client that falls behind (it would show no anatomy, or a wrong state); the per-frame
/// STRING, TRANSFORMs and SceneCloud are, oldest first.
struct Packed {
    Bytes bytes;
    bool droppable = true;
};
using Message = std::shared_ptr<const Packed>;

Message make(Bytes b, bool droppable = true) { return std::make_shared<const Packed>(Packed{std::move(b), droppable}); }

struct Client {
    Fd fd;
    std::deque<Message> queue;
    std::size_t sent_of_front = 0;  ///< bytes of queue.front() already sent
    std::size_t queued_bytes = 0;
    session::Clock::time_point last_progress = session::Clock::now();  ///< last byte sent (or queue empty)
    bool open = true;
};

/// A client that has taken nothing for this long while messages wait is dead or stuck: its
/// slot goes to someone else.
constexpr double kStuckClientSeconds = 10.0;

int status_code(TrackingState s) {
    switch (s) {
        case TrackingState::tracking: return ::igtl::StatusMessage::STATUS_OK;
        case TrackingState::lost: return ::igtl::StatusMessage::STATUS_NOT_FOUND;
        case TrackingState::searching: return ::igtl::StatusMessage::STATUS_NOT_READY;
    }
    return ::igtl::StatusMessage::STATUS_UNKNOWN_ERROR;
}

Message state_status(TrackingState s, PoseReason why, std::int64_t ticks) {
    std::string text = state_name(s);
    if (s != TrackingState::tracking && why != PoseReason::none) text += std::string(": ") + reason_name(why);
    return make(detail::status_message("EasyREG", status_code(s), state_name(s), text, {ticks}), false);
}

}  // namespace

struct IgtlSink::Impl {
    IgtlParams params;
    Fd listener;
    int wake_pipe[2] = {-1, -1};
    Message model_polydata;
    std::thread io;

    mutable std::mutex mutex;  // clients, counts, last_status, stopping
    std::vector<std::unique_ptr<Client>> clients;
    IgtlCounts counts;
    Message last_status;
    bool stopping = false;
    session::Clock::time_point last_scene{};

    ~Impl() {
        for (int fd : wake_pipe)
            if (fd >= 0) ::close(fd);
    }

    void wake() {
        const char c = 1;
        [[maybe_unused]] auto n = ::write(wake_pipe[1], &c, 1);
    }

    bool any_client() const {
        std::lock_guard lock(mutex);
        return !clients.empty();
    }

    /// Queues one message for every client; a client over its byte budget loses its oldest
    /// messages that have not started going out (never the one half on the wire).
    void broadcast(const Message& m) {
        {
            std::lock_guard lock(mutex);
            for (auto& c : clients) {
                c->queue.push_back(m);
                c->queued_bytes += m->bytes.size();
                ++counts.messages_queued;
                drop_oldest_over_budget(*c);
            }
        }
        wake();
    }

    void drop_oldest_over_budget(Client& c) {
        // Never the message half on the wire (the front, once started), never a keeper.
        for (std::size_t i = c.sent_of_front > 0 ? 1 : 0; c.queued_bytes > params.max_queued_bytes && i < c.queue.size();) {
            if (!c.queue[i]->droppable) {
                ++i;
                continue;
            }
            c.queued_bytes -= c.queue[i]->bytes.size();
            c.queue.erase(c.queue.begin() + static_cast<std::ptrdiff_t>(i));
            ++counts.messages_dropped;
        }
    }

    void accept_clients() {
        while (true) {
            Fd fd(::accept4(listener.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
            if (!fd.valid()) {
                // Out of descriptors: the listener stays readable, so back off instead of spinning.
                if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
                    std::this_thread::sleep_for(std::chrono::milliseconds(50));
                return;
            }
            std::lock_guard lock(mutex);
            if (clients.size() >= params.max_clients) {
                ++counts.clients_refused;
                continue;  // closed as it goes out of scope
            }
            net::detail::set_nodelay(fd.get());
            // Bound what the kernel holds for a client too, so a client that stops reading
            // shows up in our queue (and its drop count) within a fraction of a second.
            const int sndbuf = params.socket_send_buffer_bytes;
            ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
            auto c = std::make_unique<Client>();
            c->fd = std::move(fd);
            // What a client needs first: the anatomy to show, and the current state.
            for (const Message& m : {model_polydata, last_status})
                if (m) {
                    c->queue.push_back(m);
                    c->queued_bytes += m->bytes.size();
                }
            clients.push_back(std::move(c));
            ++counts.clients_accepted;
        }
    }

    /// Reads and discards (OpenIGTLink carries no command EasyREG accepts), at most 64 KB a
    /// turn so a client that keeps sending cannot hold the thread; false when it closed.
    static bool drain_input(Client& c) {
        std::uint8_t sink[4096];
        for (int turn = 0; turn < 16; ++turn) {
            const ssize_t n = ::recv(c.fd.get(), sink, sizeof sink, MSG_DONTWAIT);
            if (n > 0) continue;
            if (n == 0) return false;
            return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
        }
        return true;
    }

    static bool write_queued(Client& c) {
        if (c.queue.empty()) c.last_progress = session::Clock::now();
        while (!c.queue.empty()) {
            const Bytes& m = c.queue.front()->bytes;
            const ssize_t n = ::send(c.fd.get(), m.data() + c.sent_of_front, m.size() - c.sent_of_front,
                                     MSG_DONTWAIT | MSG_NOSIGNAL);
            if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
            c.sent_of_front += static_cast<std::size_t>(n);
            c.last_progress = session::Clock::now();
            if (c.sent_of_front < m.size()) return true;
            c.queued_bytes -= m.size();
            c.queue.pop_front();
            c.sent_of_front = 0;
        }
        return true;
    }

    void loop() {
        while (true) {
            std::vector<pollfd> fds = {{listener.get(), POLLIN, 0}, {wake_pipe[0], POLLIN, 0}};
            {
                std::lock_guard lock(mutex);
                if (stopping) break;
                for (const auto& c : clients)
                    fds.push_back({c->fd.get(), static_cast<short>(POLLIN | (c->queue.empty() ? 0 : POLLOUT)), 0});
            }
            ::poll(fds.data(), fds.size(), 200);
            if (fds[1].revents & POLLIN) {
                char drain[64];
                while (::read(wake_pipe[0], drain, sizeof drain) > 0) {
                }
            }
            if (fds[0].revents & POLLIN) accept_clients();
            std::lock_guard lock(mutex);
            for (std::size_t i = 0; i < clients.size() && i + 2 < fds.size(); ++i) {
                Client& c = *clients[i];
                const short ev = fds[i + 2].revents;
                if ((ev & (POLLIN | POLLHUP | POLLERR)) && !drain_input(c)) c.open = false;
                if (c.open && !write_queued(c)) c.open = false;
                if (c.open && !c.queue.empty() &&
                    std::chrono::duration<double>(session::Clock::now() - c.last_progress).count() > kStuckClientSeconds)
                    c.open = false;
            }
            const auto before = clients.size();
            clients.erase(std::remove_if(clients.begin(), clients.end(), [](const auto& c) { return !c->open; }),
                          clients.end());
            counts.clients_closed += before - clients.size();
        }
    }
};

IgtlSink::IgtlSink(IgtlParams params, const PointCloud& model) : impl_(std::make_unique<Impl>()) {
    impl_->params = std::move(params);
    impl_->listener = net::detail::listen_tcp(impl_->params.bind, impl_->params.port, 16);
    if (::pipe2(impl_->wake_pipe, O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error("OpenIGTLink: pipe failed");
    impl_->model_polydata = make(detail::polydata_message("AnatomyModel", model.points, {0}), false);
    impl_->last_status = state_status(TrackingState::searching, PoseReason::none, 0);
    impl_->io = std::thread([this] { impl_->loop(); });
}

IgtlSink::~IgtlSink() { on_close(); }

int IgtlSink::port() const { return net::detail::local_port(impl_->listener.get()); }

std::size_t IgtlSink::clients() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->clients.size();
}

IgtlCounts IgtlSink::counts() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->counts;
}

void IgtlSink::on_frame(const session::SessionFrame& f) {
    if (!f.result || !impl_->any_client()) return;
    const FrameResult& r = *f.result;
    const detail::Stamp at{r.host_ticks};
    const nlohmann::json quality = {{"sequence", r.frame_sequence}, {"state", state_name(r.state)},
                                    {"reason", reason_name(r.reason)}, {"pose_valid", r.pose_valid},
                                    {"rmse_mm", r.rmse_mm}, {"inlier_fraction", r.inlier_fraction},
                                    {"scene_points", r.scene_points}, {"latency_ms", f.latency_ms}};
    impl_->broadcast(make(detail::string_message("AnatomyPoseQuality", dump_json(quality), at)));
    if (r.pose_valid) {
        impl_->broadcast(make(detail::transform_message("AnatomyToCamera", r.T_camera_model, at)));
        if (r.T_world_model) {
            impl_->broadcast(
                make(detail::transform_message("AnatomyToWorld", *r.T_world_model, at)));
            const Pose T_world_camera = *r.T_world_model * r.T_camera_model.inverse();
            impl_->broadcast(make(detail::transform_message("CameraToWorld", T_world_camera, at)));
        }
    }
    const auto now = session::Clock::now();
    const IgtlParams& p = impl_->params;
    if (p.scene_hz > 0 && f.frame && f.camera &&
        std::chrono::duration<double>(now - impl_->last_scene).count() >= 1.0 / p.scene_hz) {
        impl_->last_scene = now;
        FrameCloudParams fp;
        fp.pixel_stride = p.scene_pixel_stride;
        const FrameCloud cloud = frame_to_cloud(*f.frame, *f.camera, fp);
        impl_->broadcast(make(detail::polydata_message("SceneCloud", cloud.cloud.points, at)));
    }
}

void IgtlSink::on_status(const session::StatusEvent& status, std::uint64_t) {
    const auto* s = std::get_if<session::StateChanged>(&status);
    if (!s) return;
    const Message m = state_status(s->to, s->reason, s->host_ticks);
    {
        std::lock_guard lock(impl_->mutex);
        impl_->last_status = m;
    }
    impl_->broadcast(m);
}

void IgtlSink::on_close() {
    if (!impl_->io.joinable()) return;
    // Give clients a moment to take what is queued, then stop.
    for (int i = 0; i < 20; ++i) {
        {
            std::lock_guard lock(impl_->mutex);
            const bool empty = std::all_of(impl_->clients.begin(), impl_->clients.end(),
                                           [](const auto& c) { return c->queue.empty(); });
            if (empty) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    {
        std::lock_guard lock(impl_->mutex);
        impl_->stopping = true;
    }
    impl_->wake();
    impl_->io.join();
    std::lock_guard lock(impl_->mutex);
    impl_->clients.clear();
}

}  // namespace easyreg::igtl
