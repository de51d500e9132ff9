#include "sink_runner.hpp"

#include <algorithm>

namespace easyreg::session::detail {

SinkThread::SinkThread(std::shared_ptr<SessionSink> sink, SinkOptions options, std::function<void(std::string)> report)
    : sink_(std::move(sink)), options_(std::move(options)), report_(std::move(report)) {
    options_.max_queued_frames = std::max<std::size_t>(1, options_.max_queued_frames);
    counts_.name = options_.name;
    thread_ = std::thread([this] { loop(); });
}

SinkThread::~SinkThread() { close(); }

void SinkThread::push(SinkItem item, bool wait_when_full) {
    const bool is_frame = std::holds_alternative<SessionFrame>(item);
    {
        std::unique_lock lock(mutex_);
        if (closing_) return;
        if (is_frame && queued_frames_ >= options_.max_queued_frames) {
            if (wait_when_full) {
                room_.wait(lock, [&] { return queued_frames_ < options_.max_queued_frames || closing_; });
                if (closing_) return;
            } else {
                // Newest wins: the sink has fallen behind, so the oldest frame it has not seen
                // goes (counted), never the events or status around it.
                auto it = std::find_if(queue_.begin(), queue_.end(),
                                       [](const SinkItem& q) { return std::holds_alternative<SessionFrame>(q); });
                queue_.erase(it);
                --queued_frames_;
                ++counts_.frames_dropped;
                if (!told_drop_ && report_) {
                    told_drop_ = true;
                    report_(options_.name + " fell behind: it loses its oldest queued frames (counted) so tracking "
                                            "never waits for it");
                }
            }
        }
        queued_frames_ += is_frame;
        queue_.push_back(std::move(item));
    }
    ready_.notify_one();
}

void SinkThread::loop() {
    while (true) {
        SinkItem item;
        {
            std::unique_lock lock(mutex_);
            ready_.wait(lock, [&] { return !queue_.empty() || closing_; });
            if (queue_.empty()) break;
            item = std::move(queue_.front());
            queue_.pop_front();
            if (std::holds_alternative<SessionFrame>(item)) --queued_frames_;
            busy_ = true;
        }
        room_.notify_one();
        deliver(item);
        {
            std::lock_guard lock(mutex_);
            busy_ = false;
        }
        idle_.notify_all();
    }
    guarded([&] { sink_->on_close(); });
}

void SinkThread::deliver(const SinkItem& item) {
    const bool ok = guarded([&] {
        if (const auto* f = std::get_if<SessionFrame>(&item)) sink_->on_frame(*f);
        else if (const auto* e = std::get_if<EventItem>(&item)) sink_->on_event(e->event, e->connection);
        else if (const auto* s = std::get_if<StatusItem>(&item)) sink_->on_status(s->status, s->connection);
    });
    std::lock_guard lock(mutex_);
    if (ok) counts_.frames_delivered += std::holds_alternative<SessionFrame>(item);
}

bool SinkThread::guarded(const std::function<void()>& call) {
    // A failing sink must not take tracking or the other sinks with it; the user is told once.
    std::string what;
    try {
        call();
        return true;
    } catch (const std::exception& e) {
        what = e.what();
    } catch (...) {
        what = "unknown error";
    }
    bool tell = false;
    {
        std::lock_guard lock(mutex_);
        ++counts_.failures;
        tell = !told_failure_;
        told_failure_ = true;
    }
    if (tell && report_) report_(options_.name + " failed: " + what);
    return false;
}

void SinkThread::drain() {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [&] { return (queue_.empty() && !busy_) || !thread_.joinable(); });
}

void SinkThread::close() {
    std::lock_guard once(close_mutex_);
    {
        std::lock_guard lock(mutex_);
        closing_ = true;
    }
    ready_.notify_one();
    room_.notify_all();
    if (thread_.joinable()) thread_.join();
}

SinkCounts SinkThread::counts() const {
    std::lock_guard lock(mutex_);
    return counts_;
}

}  // namespace easyreg::session::detail
