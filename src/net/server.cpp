#include "easyreg/net/server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "socket.hpp"

namespace easyreg::net {
namespace {

using Clock = std::chrono::steady_clock;
using detail::Fd;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::int64_t steady_ticks() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count() / 100;
}

/// One connected headset. The network thread owns reading and closing; both threads send,
/// under `send_mutex`, so messages never interleave on the wire.
struct Session {
    Fd fd;
    std::uint64_t id = 0;
    std::string peer;
    std::mutex send_mutex;
    std::atomic<bool> open{true};
    std::uint32_t send_sequence = 0;
    StreamDecoder decoder;
    bool hello_done = false;
    int frame_width = 0, frame_height = 0;  // the camera this session's frames must match
    Clock::time_point connected = Clock::now(), last_rx = Clock::now();
    Clock::time_point message_started = Clock::now();  // first byte of the message in progress
};

bool send_message(Session& s, const Message& m, std::chrono::milliseconds timeout) {
    std::lock_guard lock(s.send_mutex);
    if (!s.open) return false;
    const auto bytes = encode(m, s.send_sequence++);
    if (detail::send_all(s.fd.get(), bytes.data(), bytes.size(), timeout)) return true;
    s.open = false;  // the network thread closes it
    return false;
}

struct QueuedFrame {
    Frame frame;
    Clock::time_point received;
    std::uint64_t session = 0;
};
struct QueuedEvent {
    SessionEvent event;
    std::uint64_t session = 0;
};
using QueueItem = std::variant<QueuedFrame, QueuedEvent>;

PoseMessage pose_message(const FrameResult& r, bool catch_up) {
    PoseMessage m;
    m.frame_sequence = r.frame_sequence;
    m.host_ticks = r.host_ticks;
    m.state = r.state;
    m.reason = r.reason;
    if (r.pose_valid) m.flags |= pose_flags::kPoseValid;
    if (r.T_world_model) m.flags |= pose_flags::kWorldPose;
    if (catch_up) m.flags |= pose_flags::kCatchUp;
    if (r.pose_valid && r.velocity) m.flags |= pose_flags::kVelocityValid;
    if (r.registered) m.flags |= pose_flags::kRegistered;
    m.T_camera_model = r.T_camera_model;
    if (r.T_world_model) m.T_world_model = *r.T_world_model;
    m.rmse_mm = static_cast<float>(r.rmse_mm);
    m.inlier_fraction = static_cast<float>(r.inlier_fraction);
    m.scene_points = static_cast<std::uint32_t>(r.scene_points);
    if (r.velocity) {
        m.linear_velocity_mm_s = r.velocity->linear_mm_s.cast<float>();
        m.angular_velocity_deg_s = r.velocity->angular_deg_s.cast<float>();
    }
    return m;
}

}  // namespace

struct Server::Impl {
    ServerConfig config;
    SessionProcessor& processor;
    Fd listener;
    int wake_pipe[2] = {-1, -1};
    std::thread network_thread, processing_thread;
    std::atomic<bool> stopping{false};
    bool started = false;
    std::mutex stop_mutex;

    std::shared_ptr<Session> session;  // network thread; read by processing under session_mutex
    mutable std::mutex session_mutex;
    std::uint64_t next_session_id = 1;

    std::mutex queue_mutex;
    std::condition_variable queue_cv;
    std::deque<QueueItem> queue;
    std::size_t queued_frames = 0;
    bool network_done = false;

    mutable std::mutex stats_mutex;
    ServerStats stats;
    std::vector<double> latency_window;
    std::uint64_t received_at_last_status = 0, processed_at_last_status = 0;
    Clock::time_point last_status = Clock::now();

    Impl(ServerConfig c, SessionProcessor& p) : config(std::move(c)), processor(p) {}

    std::chrono::milliseconds send_timeout() const {
        return std::chrono::milliseconds(static_cast<int>(config.send_timeout_s * 1000));
    }

    std::shared_ptr<Session> current_session() const {
        std::lock_guard lock(session_mutex);
        return session;
    }

    void wake() {
        const char c = 1;
        [[maybe_unused]] auto n = ::write(wake_pipe[1], &c, 1);
    }

    // ---- network thread --------------------------------------------------------------------
    // Owned by the network thread: connections that have not said HELLO yet (they do not hold
    // the session slot, so a silent or unauthenticated peer never locks the headset out), and
    // closed connections draining their unread bytes so the ERROR before the close is not
    // destroyed by a TCP reset.
    std::vector<std::shared_ptr<Session>> pending;
    struct Lingering {
        Fd fd;
        Clock::time_point until;
    };
    std::vector<Lingering> lingering;
    static constexpr std::size_t kMaxPending = 4;

    void linger_close(Session& s) {
        std::lock_guard lock(s.send_mutex);
        s.open = false;
        if (!s.fd.valid()) return;
        ::shutdown(s.fd.get(), SHUT_WR);
        lingering.push_back({std::move(s.fd), Clock::now() + std::chrono::seconds(1)});
    }

    /// Closes `s` (the session or a pending connection) after its last message.
    void close_connection(const std::shared_ptr<Session>& s, const std::string& why) {
        bool was_session = false;
        {
            std::lock_guard lock(session_mutex);
            if (session == s) {
                session.reset();
                was_session = true;
            }
        }
        pending.erase(std::remove(pending.begin(), pending.end(), s), pending.end());
        linger_close(*s);
        if (was_session) spdlog::info("session {} ({}) closed: {}", s->id, s->peer, why);
        else spdlog::info("connection {} ({}) closed: {}", s->id, s->peer, why);
    }

    void fail(const std::shared_ptr<Session>& s, ErrorCode code, const std::string& text) {
        spdlog::warn("connection {} ({}): ERROR {} - {}", s->id, s->peer, error_code_name(code), text);
        send_message(*s, ErrorMessage{code, text}, std::chrono::milliseconds(200));
        {
            std::lock_guard lock(stats_mutex);
            if (code == ErrorCode::timeout) ++stats.timeouts;
            else if (code == ErrorCode::auth_failed) ++stats.rejected_auth;
            else if (code == ErrorCode::busy) ++stats.rejected_busy;
            else ++stats.protocol_errors;
        }
        close_connection(s, std::string("ERROR ") + error_code_name(code));
    }

    void enqueue(QueueItem item) {
        {
            std::lock_guard lock(queue_mutex);
            if (std::holds_alternative<QueuedFrame>(item)) {
                if (queued_frames >= config.queue_frames) {
                    // Processing has stalled for longer than the queue holds: drop the oldest
                    // (not recorded; it shows as a sequence gap in `inspect`).
                    auto it = std::find_if(queue.begin(), queue.end(),
                                           [](const QueueItem& q) { return std::holds_alternative<QueuedFrame>(q); });
                    spdlog::warn("frame queue full: frame {} dropped unprocessed and unrecorded",
                                 std::get<QueuedFrame>(*it).frame.sequence);
                    queue.erase(it);
                    --queued_frames;
                    std::lock_guard s(stats_mutex);
                    ++stats.frames_overflowed;
                }
                ++queued_frames;
            }
            queue.push_back(std::move(item));
        }
        queue_cv.notify_one();
    }

    /// A pending connection's HELLO: authenticate, then take the session slot if it is free.
    void handle_hello(const std::shared_ptr<Session>& s, Hello&& h) {
        if (!config.token.empty() && !detail::constant_time_equal(h.token, config.token))
            throw ProtocolError(ErrorCode::auth_failed, "wrong or missing token");
        if (!h.camera && !config.server_has_camera)
            throw ProtocolError(ErrorCode::no_camera, "the server has no camera model (serve --camera) and HELLO carried none");
        if (current_session()) throw ProtocolError(ErrorCode::busy, "another headset session is active");
        s->hello_done = true;
        s->last_rx = Clock::now();
        s->frame_width = h.camera ? h.camera->width() : config.camera_width;
        s->frame_height = h.camera ? h.camera->height() : config.camera_height;
        pending.erase(std::remove(pending.begin(), pending.end(), s), pending.end());
        {
            std::lock_guard lock(session_mutex);
            session = s;
        }
        {
            std::lock_guard lock(stats_mutex);
            ++stats.sessions;
        }
        spdlog::info("session {} ({}): HELLO from '{}' / '{}'{}{}", s->id, s->peer, h.device, h.app,
                     h.camera ? ", with its camera table" : "", h.T_rig_camera ? ", with T_rig_camera" : "");
        enqueue(QueuedEvent{SessionStart{h.camera, h.T_rig_camera}, s->id});
        send_message(*s, Welcome{"easyreg", config.model_name, config.model_points}, send_timeout());
    }

    void handle(const std::shared_ptr<Session>& sp, Message&& m) {
        Session& s = *sp;
        const MessageType type = type_of(m);
        if (s.hello_done && type == MessageType::hello)
            throw ProtocolError(ErrorCode::unexpected_message, "a second HELLO in one session");
        if (!s.hello_done && type != MessageType::hello)
            throw ProtocolError(ErrorCode::unexpected_message, std::string(message_type_name(type)) + " before HELLO");
        switch (type) {
            case MessageType::hello: return handle_hello(sp, std::get<Hello>(std::move(m)));
            case MessageType::frame: {
                const Frame& f = std::get<FrameMessage>(m).frame;
                if (f.width != s.frame_width || f.height != s.frame_height)
                    throw ProtocolError(ErrorCode::bad_frame, "FRAME is " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                                                                  ", the camera is " + std::to_string(s.frame_width) + "x" +
                                                                  std::to_string(s.frame_height));
                {
                    std::lock_guard lock(stats_mutex);
                    ++stats.frames_received;
                }
                return enqueue(QueuedFrame{std::move(std::get<FrameMessage>(m).frame), Clock::now(), s.id});
            }
            case MessageType::roi: return enqueue(QueuedEvent{std::get<RoiMessage>(std::move(m)), s.id});
            case MessageType::tool_points: return enqueue(QueuedEvent{std::get<ToolPointsMessage>(std::move(m)), s.id});
            case MessageType::command: return enqueue(QueuedEvent{std::get<CommandMessage>(m), s.id});
            case MessageType::ping:
                send_message(s, Pong{std::get<Ping>(m).client_ticks, steady_ticks()}, send_timeout());
                return;
            default:
                throw ProtocolError(ErrorCode::unexpected_message,
                                    std::string(message_type_name(type)) + " is a server-to-headset message");
        }
    }

    void accept_connections() {
        while (true) {
            sockaddr_storage addr{};
            socklen_t len = sizeof addr;
            Fd fd(::accept4(listener.get(), reinterpret_cast<sockaddr*>(&addr), &len, SOCK_NONBLOCK | SOCK_CLOEXEC));
            if (!fd.valid()) return;
            detail::set_nodelay(fd.get());
            auto s = std::make_shared<Session>();
            s->fd = std::move(fd);
            s->id = next_session_id++;
            s->peer = detail::peer_name(s->fd.get());
            {
                std::lock_guard lock(stats_mutex);
                ++stats.connections;
            }
            if (pending.size() >= kMaxPending) {
                fail(s, ErrorCode::busy, "too many connections waiting to say HELLO");
                continue;
            }
            spdlog::info("connection {} from {}", s->id, s->peer);
            pending.push_back(std::move(s));
        }
    }

    /// Reads what is there, up to a budget so one fast sender cannot keep the thread from
    /// its timers, the listener and shutdown.
    void read_connection(const std::shared_ptr<Session>& sp) {
        Session& s = *sp;
        std::vector<std::uint8_t> buf(256 * 1024);
        std::size_t budget = 8u * 1024 * 1024;
        while (budget > 0) {
            const ssize_t n = ::recv(s.fd.get(), buf.data(), std::min(buf.size(), budget), 0);
            if (n > 0) {
                budget -= static_cast<std::size_t>(n);
                const bool was_idle = s.decoder.pending_bytes() == 0;
                s.decoder.feed(buf.data(), static_cast<std::size_t>(n));
                s.last_rx = Clock::now();
                if (was_idle) s.message_started = s.last_rx;
                while (auto m = s.decoder.next()) {
                    handle(sp, std::move(*m));
                    if (!s.fd.valid()) return;  // closed while handling (busy)
                }
                if (s.decoder.pending_bytes() > 0 && was_idle) s.message_started = s.last_rx;
                // Only HELLO may start a connection: refuse anything else from its header.
                if (!s.hello_done)
                    if (auto h = s.decoder.pending_header(); h && h->type != MessageType::hello)
                        throw ProtocolError(ErrorCode::unexpected_message, std::string(message_type_name(h->type)) + " before HELLO");
                if (!s.open) return close_connection(sp, "the headset stopped reading (send timed out)");
                continue;
            }
            if (n == 0) {
                const std::size_t left = s.decoder.pending_bytes();
                return close_connection(sp, left > 0 ? "disconnected mid-message (" + std::to_string(left) + " bytes of it received)"
                                                     : "disconnected");
            }
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) return;
            return close_connection(sp, std::string("read failed: ") + std::strerror(errno));
        }
    }

    void check_timeouts(const std::shared_ptr<Session>& s) {
        if (!s->hello_done && seconds_since(s->connected) > config.hello_timeout_s)
            return fail(s, ErrorCode::timeout, "no HELLO within " + std::to_string(config.hello_timeout_s) + " s");
        // A message must arrive whole within the stall timeout of its first byte, so a peer
        // trickling a byte now and then cannot hold a half-sent frame forever.
        if (s->decoder.pending_bytes() > 0 && seconds_since(s->message_started) > config.stall_timeout_s)
            return fail(s, ErrorCode::timeout, "a message stalled: " + std::to_string(s->decoder.pending_bytes()) +
                                                   " bytes of it arrived in " + std::to_string(config.stall_timeout_s) + " s");
        if (s->hello_done && seconds_since(s->last_rx) > config.idle_timeout_s)
            return fail(s, ErrorCode::timeout, "nothing received for " + std::to_string(config.idle_timeout_s) + " s");
    }

    void drain_lingering(const std::vector<pollfd>& fds, std::size_t first) {
        std::uint8_t sink[4096];
        for (std::size_t i = 0; i < lingering.size(); ++i) {
            const bool readable = first + i < fds.size() && (fds[first + i].revents & (POLLIN | POLLHUP | POLLERR));
            bool done = Clock::now() > lingering[i].until;
            if (readable && !done) {
                const ssize_t n = ::recv(lingering[i].fd.get(), sink, sizeof sink, 0);
                done = n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
            }
            if (done) lingering[i].fd.reset();
        }
        lingering.erase(std::remove_if(lingering.begin(), lingering.end(), [](const Lingering& l) { return !l.fd.valid(); }),
                        lingering.end());
    }

    void status_tick() {
        if (seconds_since(last_status) < config.status_interval_s) return;
        const double dt = seconds_since(last_status);
        last_status = Clock::now();
        nlohmann::json j;
        {
            std::lock_guard lock(stats_mutex);
            stats.input_fps = (stats.frames_received - received_at_last_status) / dt;
            stats.processed_fps = (stats.frames_processed - processed_at_last_status) / dt;
            received_at_last_status = stats.frames_received;
            processed_at_last_status = stats.frames_processed;
            std::vector<double> w;
            w.swap(latency_window);
            if (!w.empty()) {
                std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
                stats.latency_ms_median_last_s = w[w.size() / 2];
            }
            j = {{"state", stats.state}, {"input_fps", stats.input_fps}, {"processed_fps", stats.processed_fps},
                 {"frames_received", stats.frames_received}, {"frames_processed", stats.frames_processed},
                 {"dropped_frames", stats.frames_dropped + stats.frames_overflowed},
                 {"latency_ms_median", stats.latency_ms_median_last_s}, {"rmse_mm", stats.rmse_mm}};
        }
        auto s = current_session();
        if (!s) return;
        spdlog::info("{:<9} in {:5.1f} fps  processed {:5.1f} fps  latency {:5.1f} ms  RMSE {:.2f} mm  dropped {}",
                     j["state"].get<std::string>(), j["input_fps"].get<double>(), j["processed_fps"].get<double>(),
                     j["latency_ms_median"].get<double>(), j["rmse_mm"].get<double>(), j["dropped_frames"].get<std::uint64_t>());
        j["event"] = "status";
        send_message(*s, StatusMessage{j.dump()}, send_timeout());
    }

    void network_loop() {
        while (!stopping) {
            std::vector<std::shared_ptr<Session>> conns = pending;
            if (auto s = current_session()) conns.push_back(s);
            std::vector<pollfd> fds = {{listener.get(), POLLIN, 0}, {wake_pipe[0], POLLIN, 0}};
            for (const auto& c : conns) fds.push_back({c->fd.get(), POLLIN, 0});
            const std::size_t first_lingering = fds.size();
            for (const auto& l : lingering) fds.push_back({l.fd.get(), POLLIN, 0});
            ::poll(fds.data(), fds.size(), 100);
            if (fds[1].revents & POLLIN) {
                char drain[64];
                while (::read(wake_pipe[0], drain, sizeof drain) > 0) {
                }
            }
            if (stopping) break;
            if (fds[0].revents & POLLIN) accept_connections();
            for (std::size_t i = 0; i < conns.size(); ++i) {
                const auto& c = conns[i];
                try {
                    if (c->fd.valid() && (fds[2 + i].revents & (POLLIN | POLLHUP | POLLERR))) read_connection(c);
                    if (c->fd.valid()) check_timeouts(c);
                    if (c->fd.valid() && !c->open) close_connection(c, "the headset stopped reading (send timed out)");
                } catch (const ProtocolError& e) {
                    if (c->fd.valid()) fail(c, e.code(), e.what());
                } catch (const std::exception& e) {  // never let one headset take the server down
                    if (c->fd.valid()) fail(c, ErrorCode::internal, std::string("internal error: ") + e.what());
                }
            }
            drain_lingering(fds, first_lingering);
            status_tick();
        }
        for (const auto& c : pending) linger_close(*c);
        pending.clear();
        if (auto s = current_session()) {
            send_message(*s, ErrorMessage{ErrorCode::shutting_down, "the server is shutting down"},
                         std::chrono::milliseconds(200));
            close_connection(s, "server shutting down");
        }
        lingering.clear();
        {
            std::lock_guard lock(queue_mutex);
            network_done = true;
        }
        queue_cv.notify_one();
    }

    // ---- processing thread -----------------------------------------------------------------

    void send_to(std::uint64_t session_id, const Message& m) {
        auto s = current_session();
        if (s && s->id == session_id && s->hello_done) send_message(*s, m, send_timeout());
    }

    void processing_loop() {
        bool catch_up = false;  // the last frame registered: work through what queued meanwhile
        while (true) {
            std::deque<QueueItem> batch;
            {
                std::unique_lock lock(queue_mutex);
                queue_cv.wait(lock, [&] { return !queue.empty() || network_done; });
                if (queue.empty() && network_done) break;
                batch.swap(queue);
                queued_frames = 0;
            }
            const bool draining = stopping;
            std::size_t newest = batch.size();
            for (std::size_t i = 0; i < batch.size(); ++i)
                if (std::holds_alternative<QueuedFrame>(batch[i])) newest = i;
            const bool batch_catch_up = catch_up;
            catch_up = false;
            std::size_t frames_in_batch = 0;
            for (const auto& item : batch) frames_in_batch += std::holds_alternative<QueuedFrame>(item);
            for (std::size_t i = 0; i < batch.size(); ++i) {
                try {
                    process_item(batch, i, newest, draining, batch_catch_up, catch_up);
                    // Catching up: the frames that queued while the backlog was worked off are
                    // taken in order too, until the queue is down to one frame at a time.
                    if (batch_catch_up && frames_in_batch > 1 && !draining) catch_up = true;
                } catch (const std::exception& e) {
                    // A frame or event the pipeline cannot handle is reported and the session
                    // goes on with the next one.
                    try {
                        spdlog::error("processing: {}", e.what());
                        const std::uint64_t sid = std::visit([](const auto& x) { return x.session; }, batch[i]);
                        send_to(sid, StatusMessage{nlohmann::json{{"event", "error"}, {"message", e.what()}}.dump(
                                         -1, ' ', false, nlohmann::json::error_handler_t::replace)});
                    } catch (...) {
                    }
                }
            }
        }
        try {
            processor.close();
        } catch (const std::exception& e) {
            spdlog::error("closing the recording: {}", e.what());
        }
    }

    /// One queued item: an event is applied; a frame is processed (POSE sent) unless a newer
    /// one in the batch replaces it, then it is only recorded. Either may produce STATUS texts.
    void process_item(std::deque<QueueItem>& batch, std::size_t i, std::size_t newest, bool draining, bool batch_catch_up,
                      bool& catch_up) {
        if (auto* e = std::get_if<QueuedEvent>(&batch[i])) {
            if (std::holds_alternative<SessionStart>(e->event)) catch_up = false;
            processor.apply(e->event);
        } else if (auto& q = std::get<QueuedFrame>(batch[i]); draining || (!batch_catch_up && i != newest)) {
            processor.drop(q.frame);
            std::lock_guard lock(stats_mutex);
            ++stats.frames_dropped;
            return;
        } else {
            const FrameResult r = processor.process(q.frame);
            catch_up = r.registered && r.pose_valid;
            PoseMessage pm = pose_message(r, batch_catch_up);
            pm.latency_ms = static_cast<float>(std::chrono::duration<double, std::milli>(Clock::now() - q.received).count());
            send_to(q.session, pm);
            std::lock_guard lock(stats_mutex);
            ++stats.frames_processed;
            if (batch_catch_up) ++stats.catch_up_frames;
            else latency_window.push_back(pm.latency_ms);
            stats.state = state_name(r.state);
            stats.rmse_mm = r.rmse_mm;
        }
        const std::uint64_t sid = std::visit([](const auto& x) { return x.session; }, batch[i]);
        for (const auto& text : processor.take_status()) send_to(sid, StatusMessage{text});
    }
};

Server::Server(ServerConfig config, SessionProcessor& processor)
    : impl_(std::make_unique<Impl>(std::move(config), processor)) {
    auto& c = impl_->config;
    if (!detail::is_loopback(c.bind) && c.token.empty())
        throw std::invalid_argument("--bind " + c.bind + " listens beyond loopback: a --token is required");
    if (c.port < 0 || c.port > 65535) throw std::invalid_argument("port " + std::to_string(c.port) + " is out of range");
    impl_->listener = detail::listen_tcp(c.bind, c.port);
    if (::pipe2(impl_->wake_pipe, O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
}

Server::~Server() {
    stop();
    for (int fd : impl_->wake_pipe)
        if (fd >= 0) ::close(fd);
}

int Server::port() const { return detail::local_port(impl_->listener.get()); }

void Server::start() {
    std::lock_guard lock(impl_->stop_mutex);
    if (impl_->started) return;
    impl_->started = true;
    impl_->processing_thread = std::thread([this] { impl_->processing_loop(); });
    impl_->network_thread = std::thread([this] { impl_->network_loop(); });
}

void Server::stop() {
    std::lock_guard lock(impl_->stop_mutex);
    impl_->stopping = true;
    impl_->wake();
    if (impl_->network_thread.joinable()) impl_->network_thread.join();
    if (impl_->processing_thread.joinable()) impl_->processing_thread.join();
    if (!impl_->started) impl_->processor.close();
}

ServerStats Server::stats() const {
    std::lock_guard lock(impl_->stats_mutex);
    return impl_->stats;
}

}  // namespace easyreg::net
