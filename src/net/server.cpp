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
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/core/ticks.hpp"

#include <sys/ioctl.h>

#include "easyreg/net/headset_sink.hpp"
#include "easyreg/net/log_text.hpp"
#include "easyreg/net/rate_limit.hpp"
#include "easyreg/net/viewer_sink.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/net/token.hpp"

namespace easyreg::net {
namespace {

using Clock = std::chrono::steady_clock;
using detail::Fd;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::int64_t steady_ticks() {
    return seconds_to_ticks(std::chrono::duration<double>(Clock::now().time_since_epoch()).count());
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
    bool viewer = false;  // a display-only connection (HELLO flags bit 2)
    int frame_width = 0, frame_height = 0;  // the camera this session's frames must match
    Clock::time_point connected = Clock::now(), last_rx = Clock::now();
    Clock::time_point message_started = Clock::now();  // first byte of the message in progress
    std::uint64_t bytes_received = 0;
    std::string device;  // HELLO's device name: the same device may take over its stale session

    // An authenticated HELLO whose camera is being built off the network thread: the
    // connection is not read until it is done, so what follows HELLO waits in the socket.
    std::optional<Hello> hello_waiting;
    std::future<std::shared_ptr<const CameraModel>> camera_built;
    std::thread camera_builder;
    [[nodiscard]] bool building_camera() const { return hello_waiting.has_value(); }

    // A headset may steer the session a few times a second, not flood it: TOOL_POINTS pass at
    // most every kToolPointsInterval (a newer set replaces one held back; the core fits only
    // the newest anyway), ROI and COMMAND within a per-session budget.
    std::optional<ToolPointsMessage> held_tool_points;
    Clock::time_point last_tool_points{};
    TokenBucket steering{40, 20};

    ~Session() {
        if (camera_builder.joinable()) camera_builder.join();
    }
};

constexpr auto kToolPointsInterval = std::chrono::milliseconds(200);
/// A session silent this long is stale: the same device's new HELLO takes it over (a live
/// headset sends 45 frames a second; one that lost its link sends nothing).
constexpr double kStaleSessionS = 0.5;
/// Cameras built at once (each up to ~1 s of one core for a 1024 x 1024 lens model).
constexpr std::size_t kMaxCameraBuilds = 2;

bool send_message(Session& s, const Message& m, std::chrono::milliseconds timeout) {
    std::lock_guard lock(s.send_mutex);
    if (!s.open) return false;
    const auto bytes = encode(m, s.send_sequence++);
    if (detail::send_all(s.fd.get(), bytes.data(), bytes.size(), timeout)) return true;
    s.open = false;  // the network thread closes it
    return false;
}

using session::SessionEvent;
using session::SessionEnd;
using session::SessionStart;
using session::SourceBatch;
using session::SourceEvent;
using session::SourceFrame;
using session::SourceItem;

}  // namespace

struct Server::Impl : session::FrameSource {
    ServerConfig config;
    session::SessionCore& core;
    Fd listener;
    int wake_pipe[2] = {-1, -1};
    std::thread network_thread, processing_thread;
    std::atomic<bool> stopping{false};
    bool started = false;
    std::mutex stop_mutex;

    std::shared_ptr<Session> session;  // network thread; read by processing under session_mutex
    std::vector<std::shared_ptr<Session>> viewers;  // likewise; read by the viewer sink
    mutable std::mutex session_mutex;
    std::uint64_t next_session_id = 1;

    std::mutex queue_mutex;
    std::condition_variable queue_cv;
    std::vector<SourceItem> queue;
    std::size_t queued_frames = 0;
    std::uint64_t overflowed_since_take = 0;
    bool network_done = false;

    mutable std::mutex stats_mutex;
    ServerStats stats;

    Impl(ServerConfig c, session::SessionCore& k) : config(std::move(c)), core(k) {}

    // ---- the session core's frame source (processing thread) ------------------------------
    bool live() const override { return true; }
    SourceBatch take(std::chrono::milliseconds timeout) override {
        SourceBatch b;
        std::unique_lock lock(queue_mutex);
        queue_cv.wait_for(lock, timeout, [&] { return !queue.empty() || network_done; });
        b.items.swap(queue);
        queued_frames = 0;
        b.overflowed = std::exchange(overflowed_since_take, 0);
        b.draining = stopping;
        b.ended = network_done && b.items.empty();
        return b;
    }

    std::chrono::milliseconds send_timeout() const {
        return std::chrono::milliseconds(static_cast<int>(config.send_timeout_s * 1000));
    }

    std::shared_ptr<Session> current_session() const {
        std::lock_guard lock(session_mutex);
        return session;
    }

    std::vector<std::shared_ptr<Session>> current_viewers() const {
        std::lock_guard lock(session_mutex);
        return viewers;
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

    // What an unauthenticated peer can cost: a wrong token per second per address after a
    // burst of five, log lines about strangers five a second.
    PerHostLimiter wrong_tokens{5, 1};
    LogThrottle stranger_log;
    TokenBucket refusal_notice{1, 1};
    std::size_t camera_builds = 0;

    /// Logs about the session itself always; about other connections (pending, refused,
    /// viewers) through the throttle, so a flood of strangers cannot flood the log.
    template <typename... Args>
    void log_about(const Session& s, spdlog::level::level_enum level, spdlog::format_string_t<Args...> fmt, Args&&... args) {
        const bool is_session = s.hello_done && !s.viewer;
        std::uint64_t suppressed = 0;
        if (!is_session && !stranger_log.admit(Clock::now(), suppressed)) return;
        spdlog::log(level, fmt, std::forward<Args>(args)...);
        if (suppressed > 0) spdlog::log(level, "({} similar lines about other connections suppressed)", suppressed);
    }

    /// Lingering costs a poll slot for up to a second: a peer that sent nothing has nothing
    /// unread that a close could turn into a reset, so it is closed at once, and a flood of
    /// closes never grows the poll set beyond kMaxLingering.
    static constexpr std::size_t kMaxLingering = 64;
    void linger_close(Session& s) {
        std::lock_guard lock(s.send_mutex);
        s.open = false;
        if (!s.fd.valid()) return;
        if (s.bytes_received == 0 || lingering.size() >= kMaxLingering) return s.fd.reset();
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
            viewers.erase(std::remove(viewers.begin(), viewers.end(), s), viewers.end());
        }
        pending.erase(std::remove(pending.begin(), pending.end(), s), pending.end());
        linger_close(*s);
        if (was_session && s->held_tool_points) enqueue(SourceEvent{std::move(*s->held_tool_points), s->id});
        if (was_session) enqueue(SourceEvent{session::SessionEnd{}, s->id});
        if (was_session) spdlog::info("session {} ({}) closed: {}", s->id, s->peer, why);
        else log_about(*s, spdlog::level::info, "{} {} ({}) closed: {}", s->viewer ? "viewer" : "connection", s->id, s->peer, why);
    }

    void fail(const std::shared_ptr<Session>& s, ErrorCode code, const std::string& text) {
        log_about(*s, spdlog::level::warn, "connection {} ({}): ERROR {} - {}", s->id, s->peer, error_code_name(code), text);
        send_message(*s, ErrorMessage{code, text}, std::chrono::milliseconds(200));
        {
            std::lock_guard lock(stats_mutex);
            if (code == ErrorCode::timeout) ++stats.timeouts;
            else if (code == ErrorCode::auth_failed) ++stats.rejected_auth;
            else if (code == ErrorCode::busy) ++stats.rejected_busy;
            else if (code == ErrorCode::superseded) ++stats.superseded;
            else ++stats.protocol_errors;
        }
        close_connection(s, std::string("ERROR ") + error_code_name(code));
    }

    void enqueue(SourceItem item) {
        {
            std::lock_guard lock(queue_mutex);
            if (std::holds_alternative<SourceFrame>(item)) {
                if (queued_frames >= config.queue_frames) {
                    // Processing has stalled for longer than the queue holds: drop the oldest
                    // (not recorded; it shows as a sequence gap in `inspect` and in STATUS).
                    auto it = std::find_if(queue.begin(), queue.end(),
                                           [](const SourceItem& q) { return std::holds_alternative<SourceFrame>(q); });
                    spdlog::warn("frame queue full: frame {} dropped unprocessed and unrecorded",
                                 std::get<SourceFrame>(*it).frame.sequence);
                    queue.erase(it);
                    --queued_frames;
                    ++overflowed_since_take;
                    std::lock_guard s(stats_mutex);
                    ++stats.frames_overflowed;
                }
                ++queued_frames;
            }
            queue.push_back(std::move(item));
        }
        queue_cv.notify_one();
    }

    /// Before anything else about a HELLO is looked at: an address that keeps guessing gets
    /// one guess a second, and its extra tries are refused without a comparison.
    void authenticate(const Session& s, const Hello& h) {
        if (config.token.empty()) return;
        const auto host = detail::peer_host(s.peer);
        const auto now = Clock::now();
        if (!wrong_tokens.allowed(host, now))
            throw ProtocolError(ErrorCode::auth_failed, "too many wrong tokens from " + host + ": wait " +
                                                            std::to_string(wrong_tokens.wait_s(host, now)).substr(0, 4) + " s");
        if (!detail::constant_time_equal(h.token, config.token)) {
            wrong_tokens.charge(host, now);
            throw ProtocolError(ErrorCode::auth_failed, "wrong or missing token");
        }
    }

    /// The session a HELLO from `h.device` may take over (null when the slot is free); throws
    /// busy when the slot is held by a live session or another device.
    std::shared_ptr<Session> session_to_supersede(const Hello& h) {
        auto current = current_session();
        if (!current) return nullptr;
        const double silent_s = seconds_since(current->last_rx);
        if (!h.device.empty() && h.device == current->device && silent_s >= kStaleSessionS) return current;
        throw ProtocolError(ErrorCode::busy, "another headset session is active (last message " +
                                                 std::to_string(static_cast<int>(silent_s * 1000)) + " ms ago)");
    }

    /// A pending connection's HELLO: authenticate, then take the session slot if it is free
    /// (building the headset's camera first, on another thread, when HELLO carried one).
    void handle_hello(const std::shared_ptr<Session>& s, Hello&& h) {
        authenticate(*s, h);
        if (h.viewer) return accept_viewer(s, h);
        if (!config.accept_headsets)
            throw ProtocolError(ErrorCode::unexpected_message, "this server takes its frames from " + config.frame_source +
                                                                   ": connect as a viewer (HELLO flags bit 2)");
        if (h.camera_block.empty() && !config.server_has_camera)
            throw ProtocolError(ErrorCode::no_camera, "the server has no camera model (serve --camera) and HELLO carried none");
        (void)session_to_supersede(h);  // refuse a busy slot before any per-pixel work
        if (h.camera_block.empty()) return start_session(s, std::move(h), nullptr);
        if (camera_builds >= kMaxCameraBuilds)
            throw ProtocolError(ErrorCode::busy, "the server is preparing other headsets' cameras: try again");
        ++camera_builds;
        std::promise<std::shared_ptr<const CameraModel>> built;
        s->camera_built = built.get_future();
        const int wake_fd = wake_pipe[1];
        s->camera_builder = std::thread([block = std::move(h.camera_block), built = std::move(built), wake_fd]() mutable {
            try {
                built.set_value(build_hello_camera(block));
            } catch (...) {
                built.set_exception(std::current_exception());
            }
            const char c = 1;
            [[maybe_unused]] auto n = ::write(wake_fd, &c, 1);
        });
        h.camera_block.clear();
        s->hello_waiting = std::move(h);
    }

    /// Pending connections whose camera is built: refused (bad_camera) or given the session.
    void finish_camera_builds() {
        for (const auto& s : std::vector<std::shared_ptr<Session>>(pending)) {
            if (!s->building_camera() || s->camera_built.wait_for(std::chrono::seconds(0)) != std::future_status::ready) continue;
            s->camera_builder.join();
            --camera_builds;
            Hello h = std::move(*s->hello_waiting);
            s->hello_waiting.reset();
            try {
                start_session(s, std::move(h), s->camera_built.get());
            } catch (const ProtocolError& e) {
                fail(s, e.code(), e.what());
            }
        }
    }

    void start_session(const std::shared_ptr<Session>& s, Hello&& h, std::shared_ptr<const CameraModel> camera) {
        if (auto stale = session_to_supersede(h))
            fail(stale, ErrorCode::superseded, "a new session from the same device took over this one (silent for " +
                                                   std::to_string(static_cast<int>(seconds_since(stale->last_rx) * 1000)) + " ms)");
        s->hello_done = true;
        s->device = h.device;
        s->last_rx = Clock::now();
        s->frame_width = camera ? camera->width() : config.camera_width;
        s->frame_height = camera ? camera->height() : config.camera_height;
        pending.erase(std::remove(pending.begin(), pending.end(), s), pending.end());
        {
            std::lock_guard lock(session_mutex);
            session = s;
        }
        {
            std::lock_guard lock(stats_mutex);
            ++stats.sessions;
        }
        spdlog::info("session {} ({}): HELLO from '{}' / '{}'{}{}", s->id, s->peer, log_safe(h.device), log_safe(h.app),
                     camera ? ", with its camera table" : "", h.T_rig_camera ? ", with T_rig_camera" : "");
        SessionStart start{camera, h.T_rig_camera, camera ? "headset" : config.camera_is_bundled ? "bundled" : "server", ""};
        if (!camera && config.camera_is_bundled) {
            // Every HoloLens 2 has its own unit-ray table: another device's bends every ray a
            // little, which no quality gate notices (the surface is still smooth, only wrong).
            start.camera_warning = "HELLO carried no camera table, so the server un-projects this headset's depth with the "
                                   "bundled AHAT table of another HoloLens 2; every device's table differs, which biases "
                                   "positions. Send the device's table in HELLO, or start serve with --camera.";
            spdlog::warn("session {}: {}", s->id, start.camera_warning);
        }
        // WELCOME first: nothing about the session (its first STATUS) may reach the headset before it.
        send_message(*s, Welcome{config.server_name, config.model_name, config.model_points, false}, send_timeout());
        enqueue(SourceEvent{std::move(start), s->id});
    }

    /// A display-only connection: it takes no session slot, only a viewer's.
    void accept_viewer(const std::shared_ptr<Session>& s, const Hello& h) {
        if (current_viewers().size() >= config.max_viewers)  // only this thread adds viewers
            throw ProtocolError(ErrorCode::busy, std::to_string(config.max_viewers) + " viewers are connected already (server.max_viewers)");
        s->hello_done = true;
        s->viewer = true;
        s->last_rx = Clock::now();
        pending.erase(std::remove(pending.begin(), pending.end(), s), pending.end());
        {
            std::lock_guard lock(stats_mutex);
            ++stats.viewers;
        }
        spdlog::info("viewer {} ({}): HELLO from '{}' / '{}'", s->id, s->peer, log_safe(h.device), log_safe(h.app));
        // WELCOME before it joins the viewers: the viewer sink must not send it a POSE first.
        send_message(*s, Welcome{config.server_name, config.model_name, config.model_points, true}, viewer_send_timeout());
        std::lock_guard lock(session_mutex);
        viewers.push_back(s);
    }

    /// A viewer must take each message within this, or it is closed: the network thread and the
    /// viewers' sink both send to it, and neither may wait long on a display that stopped reading.
    static std::chrono::milliseconds viewer_send_timeout() { return std::chrono::milliseconds(250); }

    /// Into the source queue in arrival order with the headset's own events when the server is
    /// the frame source; otherwise through the core, which applies it after its next batch.
    void submit_viewer_event(session::SessionEvent event) {
        if (!config.accept_headsets) return core.submit(std::move(event));
        const auto s = current_session();
        enqueue(SourceEvent{std::move(event), s ? s->id : 0});
    }

    /// A viewer's message: it may steer the session (region, commands) but sends no frames.
    void handle_viewer(Session& s, Message&& m, MessageType type) {
        if ((type == MessageType::roi || type == MessageType::command) && !steering_allowed(s, type)) return;
        switch (type) {
            case MessageType::roi: return submit_viewer_event(std::get<RoiMessage>(std::move(m)));
            case MessageType::command: return submit_viewer_event(std::get<CommandMessage>(m));
            case MessageType::ping:
                send_message(s, Pong{std::get<Ping>(m).client_ticks, steady_ticks()}, viewer_send_timeout());
                return;
            default:
                throw ProtocolError(ErrorCode::unexpected_message,
                                    std::string("a viewer may send ROI, COMMAND and PING, not ") + message_type_name(type));
        }
    }

    void handle(const std::shared_ptr<Session>& sp, Message&& m) {
        Session& s = *sp;
        const MessageType type = type_of(m);
        if (s.hello_done && type == MessageType::hello)
            throw ProtocolError(ErrorCode::unexpected_message, "a second HELLO in one session");
        if (!s.hello_done && type != MessageType::hello)
            throw ProtocolError(ErrorCode::unexpected_message, std::string(message_type_name(type)) + " before HELLO");
        if (s.viewer) return handle_viewer(s, std::move(m), type);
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
                SourceFrame q;
                q.frame = std::move(std::get<FrameMessage>(m).frame);
                q.connection = s.id;
                return enqueue(std::move(q));
            }
            case MessageType::roi:
                if (steering_allowed(s, type)) enqueue(SourceEvent{std::get<RoiMessage>(std::move(m)), s.id});
                return;
            case MessageType::tool_points: return submit_tool_points(s, std::get<ToolPointsMessage>(std::move(m)));
            case MessageType::command:
                if (steering_allowed(s, type)) enqueue(SourceEvent{std::get<CommandMessage>(m), s.id});
                return;
            case MessageType::ping:
                send_message(s, Pong{std::get<Ping>(m).client_ticks, steady_ticks()}, send_timeout());
                return;
            default:
                throw ProtocolError(ErrorCode::unexpected_message,
                                    std::string(message_type_name(type)) + " is a server-to-headset message");
        }
    }

    /// ROI and COMMAND within the session's budget (20 a second after a burst of 40); beyond
    /// it they are dropped, counted and logged (throttled): no headset needs more, and each
    /// one reaches every sink and the events file.
    bool steering_allowed(Session& s, MessageType type) {
        if (s.steering.take(Clock::now())) return true;
        {
            std::lock_guard lock(stats_mutex);
            ++stats.steering_dropped;
        }
        std::uint64_t suppressed = 0;
        if (stranger_log.admit(Clock::now(), suppressed))
            spdlog::warn("connection {} ({}): {} dropped: more than 20 ROI/COMMAND a second{}", s.id, s.peer,
                         message_type_name(type),
                         suppressed ? " (" + std::to_string(suppressed) + " similar lines suppressed)" : std::string());
        return false;
    }

    void submit_tool_points(Session& s, ToolPointsMessage&& m) {
        if (Clock::now() - s.last_tool_points >= kToolPointsInterval) {
            s.last_tool_points = Clock::now();
            return enqueue(SourceEvent{std::move(m), s.id});
        }
        if (s.held_tool_points) {
            std::lock_guard lock(stats_mutex);
            ++stats.tool_points_superseded;
        }
        s.held_tool_points = std::move(m);  // sent on when its interval is up (flush_tool_points)
    }

    void flush_tool_points(Session& s) {
        if (s.held_tool_points && Clock::now() - s.last_tool_points >= kToolPointsInterval) {
            s.last_tool_points = Clock::now();
            enqueue(SourceEvent{std::move(*s.held_tool_points), s.id});
            s.held_tool_points.reset();
        }
    }

    /// Makes room for one more connection waiting to say HELLO: the oldest one that has sent
    /// nothing (and has nothing waiting to be read) goes first, else the oldest. A headset
    /// sends HELLO as soon as it connects, so peers that connect and say nothing cannot keep
    /// it out by filling the slots.
    void evict_one_pending() {
        std::shared_ptr<Session> victim;
        for (const auto& p : pending) {
            if (p->building_camera()) continue;
            int waiting = 0;
            ::ioctl(p->fd.get(), FIONREAD, &waiting);
            const bool silent = p->bytes_received == 0 && waiting == 0;
            if (!victim) victim = p;
            if (silent) {
                victim = p;
                break;  // pending is in arrival order: the first silent one is the oldest
            }
        }
        if (victim) fail(victim, ErrorCode::busy, "too many connections waiting to say HELLO: the oldest silent one is closed");
    }

    /// An address that has used its wrong-token budget is closed at accept, unread: a guessing
    /// flood then costs the server an accept and a close per try, not a HELLO each. One such
    /// connection a second is told why.
    bool refuse_guessing_address(Session& s) {
        if (config.token.empty()) return false;
        const auto host = detail::peer_host(s.peer);
        const auto now = Clock::now();
        if (wrong_tokens.allowed(host, now)) return false;
        {
            std::lock_guard lock(stats_mutex);
            ++stats.rejected_auth;
        }
        if (refusal_notice.take(now)) {
            const auto bytes = encode(ErrorMessage{ErrorCode::auth_failed, "too many wrong tokens from " + host + ": wait " +
                                                                              std::to_string(wrong_tokens.wait_s(host, now)).substr(0, 4) + " s"}, 0);
            [[maybe_unused]] auto n = ::send(s.fd.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
            log_about(s, spdlog::level::warn, "connection {} ({}): closed unread: too many wrong tokens from its address", s.id, s.peer);
        }
        return true;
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
            if (refuse_guessing_address(*s)) continue;
            if (pending.size() >= config.max_pending) evict_one_pending();
            if (pending.size() >= config.max_pending) {  // every slot is building a camera
                fail(s, ErrorCode::busy, "too many connections waiting to say HELLO");
                continue;
            }
            log_about(*s, spdlog::level::info, "connection {} from {}", s->id, s->peer);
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
                s.bytes_received += static_cast<std::size_t>(n);
                const bool was_idle = s.decoder.pending_bytes() == 0;
                s.decoder.feed(buf.data(), static_cast<std::size_t>(n));
                s.last_rx = Clock::now();
                if (was_idle) s.message_started = s.last_rx;
                bool completed = false;
                while (auto m = s.decoder.next()) {
                    completed = true;
                    handle(sp, std::move(*m));
                    if (!s.fd.valid()) return;  // closed while handling (busy)
                    // HELLO's camera is being built: the rest stays unread until it is done.
                    if (s.building_camera()) return;
                }
                // A message that began in this read: its stall clock starts now (back-to-back
                // large messages never leave the decoder idle, yet none of them stalls).
                if (completed && s.decoder.pending_bytes() > 0) s.message_started = s.last_rx;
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
        if (s->building_camera()) return;  // its HELLO is in; the build is bounded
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

    void network_loop() {
        while (!stopping) {
            std::vector<std::shared_ptr<Session>> conns = pending;
            if (auto s = current_session()) conns.push_back(s);
            for (auto& v : current_viewers()) conns.push_back(std::move(v));
            std::vector<pollfd> fds = {{listener.get(), POLLIN, 0}, {wake_pipe[0], POLLIN, 0}};
            // A connection whose camera is being built is not read (fd -1: poll skips it).
            for (const auto& c : conns) fds.push_back({c->building_camera() ? -1 : c->fd.get(), POLLIN, 0});
            const std::size_t first_lingering = fds.size();
            for (const auto& l : lingering) fds.push_back({l.fd.get(), POLLIN, 0});
            ::poll(fds.data(), fds.size(), 100);
            if (fds[1].revents & POLLIN) {
                char drain[64];
                while (::read(wake_pipe[0], drain, sizeof drain) > 0) {
                }
            }
            if (stopping) break;
            finish_camera_builds();
            if (fds[0].revents & POLLIN) accept_connections();
            for (std::size_t i = 0; i < conns.size(); ++i) {
                const auto& c = conns[i];
                try {
                    // A camera just built: read what waited behind its HELLO now.
                    const bool readable = (fds[2 + i].revents & (POLLIN | POLLHUP | POLLERR)) || (fds[2 + i].fd < 0 && !c->building_camera());
                    if (c->fd.valid() && !c->building_camera() && readable) read_connection(c);
                    if (c->fd.valid()) flush_tool_points(*c);
                    if (c->fd.valid()) check_timeouts(c);
                    if (c->fd.valid() && !c->open) close_connection(c, "the headset stopped reading (send timed out)");
                } catch (const ProtocolError& e) {
                    if (c->fd.valid()) fail(c, e.code(), e.what());
                } catch (const std::exception& e) {  // never let one headset take the server down
                    if (c->fd.valid()) fail(c, ErrorCode::internal, std::string("internal error: ") + e.what());
                }
            }
            drain_lingering(fds, first_lingering);
        }
        for (const auto& c : pending) linger_close(*c);
        pending.clear();
        auto closing = current_viewers();
        if (auto s = current_session()) closing.push_back(s);
        for (const auto& s : closing) {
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

    /// To every viewer in turn; one that does not take it within the viewers' send timeout is
    /// marked closed (the network thread closes it).
    void send_to_viewers(const Message& m) {
        const auto vs = current_viewers();
        for (const auto& v : vs) send_message(*v, m, viewer_send_timeout());
    }

    void processing_loop() {
        try {
            core.run(*this);
        } catch (const std::exception& e) {
            spdlog::error("session core stopped: {}", e.what());
        }
    }
};

Server::Server(ServerConfig config, session::SessionCore& core)
    : impl_(std::make_unique<Impl>(std::move(config), core)) {
    auto& c = impl_->config;
    if (auto problem = token_problem(c.token)) throw std::invalid_argument("--token: " + *problem);
    if (auto problem = server_config_problem(c)) throw std::invalid_argument(*problem);
    if (!detail::is_loopback(c.bind) && c.token.empty())
        throw std::invalid_argument("--bind " + c.bind + " listens beyond loopback: a --token is required");
    if (c.port < 0 || c.port > 65535) throw std::invalid_argument("port " + std::to_string(c.port) + " is out of range");
    impl_->listener = detail::listen_tcp(c.bind, c.port);
    if (::pipe2(impl_->wake_pipe, O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    // Last, so a server that failed to start leaves no sink behind in the core. A few POSEs
    // may wait for a slow link; beyond that the oldest unsent go (they would be stale).
    Impl* impl = impl_.get();
    if (c.accept_headsets)
        core.add_sink(std::make_shared<HeadsetSink>([impl](std::uint64_t id, const Message& m) { impl->send_to(id, m); }),
                      {"headset", 8});
    // Deeper than the headset's queue, so a viewer on a healthy link sees every POSE the
    // headset sees, even through the catch-up burst after a registration.
    core.add_sink(std::make_shared<ViewerSink>([impl](const Message& m) { impl->send_to_viewers(m); }), {"viewers", 32});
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
    if (impl_->config.accept_headsets) impl_->processing_thread = std::thread([this] { impl_->processing_loop(); });
    impl_->network_thread = std::thread([this] { impl_->network_loop(); });
}

void Server::stop() {
    std::lock_guard lock(impl_->stop_mutex);
    impl_->stopping = true;
    impl_->wake();
    if (impl_->network_thread.joinable()) impl_->network_thread.join();
    if (impl_->processing_thread.joinable()) impl_->processing_thread.join();
}

std::size_t Server::viewers_connected() const { return impl_->current_viewers().size(); }

ServerStats Server::stats() const {
    ServerStats s;
    {
        std::lock_guard lock(impl_->stats_mutex);
        s = impl_->stats;
    }
    const session::SessionCounts c = impl_->core.lifetime_counts();
    s.frames_processed = c.frames_processed;
    s.frames_dropped = c.frames_dropped;
    s.catch_up_frames = c.catch_up_frames;
    return s;
}

}  // namespace easyreg::net
