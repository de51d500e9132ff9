#pragma once
// `serve --hl2ss HOST`: a stock hl2ss app on a real HoloLens 2 as the session's frame source.
// It connects out to the headset's RM Depth AHAT port, takes the device's calibration (from
// the cache folder, else mode 2, then cached in hl2ss's own layout), streams mode 1 with the
// lossless profile, and reconnects with back-off when the headset drops, sleeps or restarts
// the app — the session keeps its registration, and re-finds the anatomy as after any loss.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/session/source.hpp"

namespace easyreg::net {

struct Hl2ssParams {
    std::string host;
    int port = hl2ss::kAhatPort;
    int divisor = 1;                        ///< every divisor-th sensor frame (45 / divisor fps)
    std::filesystem::path calibration_dir;  ///< the cache; empty: a folder per host beside the binary's cwd
    std::size_t queue_frames = 64;
    double connect_timeout_s = 3.0;
    double read_timeout_s = 5.0;            ///< a packet must arrive whole within this
    double max_backoff_s = 10.0;
};

struct Hl2ssCounts {
    std::uint64_t connections = 0, reconnects = 0, packets = 0, overflowed = 0, without_pose = 0;
};

class Hl2ssSource : public session::FrameSource {
public:
    /// `log(level, text)`: 0 info, 1 warning (the source's own lines: connects, errors, back-off).
    Hl2ssSource(Hl2ssParams params, std::function<void(int, const std::string&)> log);
    ~Hl2ssSource() override;

    /// Fetches or loads the calibration (blocking, with the connect timeout) and starts
    /// streaming on a thread. Throws InputError/std::runtime_error when no calibration can be had.
    void start();
    /// Ends the stream: the next take() says ended.
    void stop();
    [[nodiscard]] const hl2ss::Calibration& calibration() const { return calibration_; }
    [[nodiscard]] session::SourceBatch take(std::chrono::milliseconds timeout) override;
    [[nodiscard]] bool live() const override { return true; }
    [[nodiscard]] Hl2ssCounts counts() const;

private:
    void stream_loop();
    bool stream_once();  ///< one connection: false when stopping
    void push(hl2ss::AhatPacket&& packet);

    Hl2ssParams params_;
    std::function<void(int, const std::string&)> log_;
    hl2ss::Calibration calibration_;
    std::thread thread_;
    std::atomic<bool> stopping_{false};
    std::atomic<int> socket_{-1};
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    std::vector<session::SourceItem> queue_;
    std::size_t queued_frames_ = 0;
    std::uint64_t overflowed_since_take_ = 0;
    bool ended_ = false;
    Hl2ssCounts counts_;
};

}  // namespace easyreg::net
