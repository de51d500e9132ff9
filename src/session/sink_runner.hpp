#pragma once
// One sink's thread and bounded queue (private to the session core).
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <variant>

#include "easyreg/session/sink.hpp"

namespace easyreg::session::detail {

struct EventItem {
    SessionEvent event;
    std::uint64_t connection = 0;
};
struct StatusItem {
    StatusEvent status;
    std::uint64_t connection = 0;
};
using SinkItem = std::variant<SessionFrame, EventItem, StatusItem>;

class SinkThread {
public:
    SinkThread(std::shared_ptr<SessionSink> sink, SinkOptions options);
    ~SinkThread();
    /// `wait_when_full`: block until there is room (a recording source) instead of dropping
    /// the oldest queued frame. Events and status are never dropped.
    void push(SinkItem item, bool wait_when_full);
    /// Delivers what is queued, calls on_close, joins.
    void close();
    [[nodiscard]] SinkCounts counts() const;

private:
    void loop();

    std::shared_ptr<SessionSink> sink_;
    SinkOptions options_;
    mutable std::mutex mutex_;
    std::condition_variable ready_, room_;
    std::deque<SinkItem> queue_;
    std::size_t queued_frames_ = 0;
    bool closing_ = false;
    SinkCounts counts_;
    std::thread thread_;
};

}  // namespace easyreg::session::detail
