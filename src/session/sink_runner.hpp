#pragma once
// One sink's thread and bounded queue (private to the session core).
#include <condition_variable>
#include <deque>
#include <functional>
#include <string>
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
    /// `report(text)`: told once when the sink first fails (with the exception's text) and
    /// once when it first falls behind and drops a frame.
    SinkThread(std::shared_ptr<SessionSink> sink, SinkOptions options, std::function<void(std::string)> report = {});
    ~SinkThread();
    /// `wait_when_full`: block until there is room (a recording source) instead of dropping
    /// the oldest queued frame. Events and status are never dropped.
    void push(SinkItem item, bool wait_when_full);
    /// Waits until everything queued so far has been delivered.
    void drain();
    /// Delivers what is queued, calls on_close, joins.
    void close();
    [[nodiscard]] SinkCounts counts() const;

private:
    void loop();
    void deliver(const SinkItem& item);
    /// Runs a sink call; false (counted, the first failure told) when it threw.
    bool guarded(const std::function<void()>& call);

    std::shared_ptr<SessionSink> sink_;
    SinkOptions options_;
    std::function<void(std::string)> report_;
    bool told_failure_ = false, told_drop_ = false;
    bool busy_ = false;  ///< an item is being delivered
    mutable std::mutex mutex_;
    std::condition_variable ready_, room_, idle_;
    std::deque<SinkItem> queue_;
    std::size_t queued_frames_ = 0;
    bool closing_ = false;
    SinkCounts counts_;
    std::mutex close_mutex_;
    std::thread thread_;
};

}  // namespace easyreg::session::detail
