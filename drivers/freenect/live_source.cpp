// LiveSource over libfreenect's async API. See the header for the threading and watchdog contract.
//
// The reader thread owns the whole libfreenect session (init, open, start, event loop, stop,
// close, shutdown). The callbacks run inside freenect_process_events_timeout on that thread and
// copy the buffers at once; after each slice the thread reads the tilt state (a USB control
// transfer, which must not run inside a callback) and hands the finished frames to `Shared`.
// The reader holds a shared_ptr to `Shared`, so a reader that had to be abandoned never touches
// freed memory of ours.
#include <libfreenect.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "unstack/core/error.hpp"
#include "unstack/drivers/freenect.hpp"

namespace unstack {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kTicksPerSecond = 60e6;  // ~2,000,000 ticks per frame at 30 Hz (KINECT.md)

std::atomic<bool> g_abandoned{false};

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

struct LiveSource::Shared {
  std::mutex m;
  std::condition_variable cv;
  std::deque<FrameData> queue;  // read, not yet taken by next(); oldest first
  std::uint64_t dropped = 0;
  std::string failure;  // why the event loop ended (empty while it runs)
  bool stop = false;
  bool exited = false;  // the reader left libfreenect for good
  Clock::time_point started = Clock::now();
  std::optional<Clock::time_point> last_depth;
};

namespace {

/// Reader-thread-local state the callbacks fill (reached through freenect_get_user).
struct Session {
  LiveOptions options;
  std::vector<FrameData> ready;  // depth frames completed during the current slice
  std::optional<RgbImage> rgb;   // newest RGB image and its stamps
  std::uint32_t rgb_device_time = 0;
  double rgb_host_time = 0;
};

void on_depth(freenect_device* dev, void* depth, std::uint32_t ts) {
  auto* s = static_cast<Session*>(freenect_get_user(dev));
  const auto* px = static_cast<const std::uint16_t*>(depth);
  FrameData d;
  d.host_time = unix_now();
  d.depth_device_time = ts;
  d.raw_disparity =
      DisparityImage(kWidth, kHeight, std::vector<std::uint16_t>(px, px + kWidth * kHeight));
  if (s->rgb) {
    const auto gap = static_cast<std::int32_t>(ts - s->rgb_device_time);  // modulo 2^32
    const auto tolerance = static_cast<std::int64_t>(s->options.pair_tolerance_s * kTicksPerSecond);
    if (std::abs(static_cast<std::int64_t>(gap)) <= tolerance) {
      d.rgb = s->rgb;
      d.rgb_device_time = s->rgb_device_time;
      d.rgb_host_time = s->rgb_host_time;
    }
  }
  d.origin.source = "freenect";
  s->ready.push_back(std::move(d));
}

void on_video(freenect_device* dev, void* video, std::uint32_t ts) {
  auto* s = static_cast<Session*>(freenect_get_user(dev));
  const auto* px = static_cast<const Rgb8*>(video);
  s->rgb = RgbImage(kWidth, kHeight, std::vector<Rgb8>(px, px + kWidth * kHeight));
  s->rgb_device_time = ts;
  s->rgb_host_time = unix_now();
}

/// Opens the device and runs the event loop until told to stop or the loop fails. Returns the
/// failure ("" when stopped).
std::string run_session(LiveSource::Shared& shared, const LiveOptions& o) {
  Session session{o, {}, {}, 0, 0};
  freenect_context* ctx = nullptr;
  if (freenect_init(&ctx, nullptr) < 0 || ctx == nullptr) return "libfreenect could not start";
  freenect_set_log_level(ctx, FREENECT_LOG_ERROR);
  freenect_select_subdevices(
      ctx, static_cast<freenect_device_flags>(FREENECT_DEVICE_CAMERA |
                                              (o.accel ? FREENECT_DEVICE_MOTOR : 0)));
  freenect_device* dev = nullptr;
  std::string failure;
  if (freenect_open_device(ctx, &dev, o.device_index) < 0) {
    freenect_shutdown(ctx);
    return "cannot open Kinect #" + std::to_string(o.device_index);
  }
  freenect_set_user(dev, &session);
  freenect_set_depth_callback(dev, on_depth);
  freenect_set_depth_mode(
      dev, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT));
  if (freenect_start_depth(dev) < 0) failure = "cannot start the depth stream";
  if (failure.empty() && o.rgb) {
    freenect_set_video_callback(dev, on_video);
    freenect_set_video_mode(
        dev, freenect_find_video_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_VIDEO_RGB));
    if (freenect_start_video(dev) < 0) failure = "cannot start the RGB stream";
  }
  const std::size_t capacity = std::max<std::size_t>(1, o.queue_capacity);
  while (failure.empty()) {
    {
      std::lock_guard lock(shared.m);
      if (shared.stop) break;
    }
    timeval slice{0, 100000};  // 100 ms: the longest the loop ever blocks
    if (freenect_process_events_timeout(ctx, &slice) < 0) {
      failure = LiveSource::under_fakenect()
                    ? "end of the fakenect recording"
                    : "libfreenect's event loop failed (Kinect unplugged?)";
    }
    if (session.ready.empty()) continue;
    std::optional<AccelSample> accel;
    if (o.accel && freenect_update_tilt_state(dev) == 0) {
      if (freenect_raw_tilt_state* t = freenect_get_tilt_state(dev)) {
        accel = AccelSample{t->accelerometer_x,
                            t->accelerometer_y,
                            t->accelerometer_z,
                            t->tilt_angle,
                            static_cast<std::uint8_t>(t->tilt_status),
                            unix_now()};
      }
    }
    std::lock_guard lock(shared.m);
    for (auto& d : session.ready) {
      d.accel = accel;
      if (shared.queue.size() >= capacity) {
        shared.queue.pop_front();
        ++shared.dropped;
      }
      shared.queue.push_back(std::move(d));
    }
    session.ready.clear();
    shared.last_depth = Clock::now();
    shared.cv.notify_all();
  }
  freenect_stop_depth(dev);
  if (o.rgb) freenect_stop_video(dev);
  freenect_close_device(dev);
  freenect_shutdown(ctx);
  return failure;
}

void reader_main(std::shared_ptr<LiveSource::Shared> shared, LiveOptions o) {
  std::string failure = run_session(*shared, o);
  std::lock_guard lock(shared->m);
  shared->failure = failure.empty() ? "stopped" : failure;
  shared->exited = true;
  shared->cv.notify_all();
}

}  // namespace

int LiveSource::device_count() {
  freenect_context* ctx = nullptr;
  if (freenect_init(&ctx, nullptr) < 0 || ctx == nullptr) return 0;
  freenect_set_log_level(ctx, FREENECT_LOG_FATAL);
  const int n = freenect_num_devices(ctx);
  freenect_shutdown(ctx);
  return n < 0 ? 0 : n;
}

bool LiveSource::under_fakenect() { return std::getenv("FAKENECT_PATH") != nullptr; }

bool LiveSource::threads_abandoned() { return g_abandoned.load(); }

LiveSource::LiveSource(LiveOptions options) : options_(std::move(options)) {
  const int n = device_count();
  if (n <= options_.device_index) {
    throw DeviceError("no Kinect found (libfreenect sees " + std::to_string(n) +
                      " device(s); asked for #" + std::to_string(options_.device_index) + ")");
  }
  info_.kind = "freenect";
  info_.location = under_fakenect() ? std::string("fakenect:") + std::getenv("FAKENECT_PATH")
                                    : "kinect:" + std::to_string(options_.device_index);
  info_.calibration = options_.calibration;
  info_.has_accel = options_.accel;
  start_reader();
}

void LiveSource::start_reader() {
  {
    std::lock_guard lock(shared_mu_);  // interrupt() reads shared_ from another thread
    shared_ = std::make_shared<Shared>();
  }
  reader_ = std::make_unique<std::thread>(reader_main, shared_, options_);
}

void LiveSource::stop_reader() {
  if (!reader_) return;
  std::unique_lock lock(shared_->m);
  shared_->stop = true;
  // One event-loop slice is 100 ms; the timeout leaves room for libusb's own teardown. An
  // interrupted run (a signal) waits at most a second: a reader stuck in a stalled device (fakenect
  // sleeps through a gap in its recording) is then abandoned rather than waited for.
  const auto wait = interrupted_ ? std::min(options_.timeout, std::chrono::milliseconds(1000))
                                 : options_.timeout;
  const bool left = shared_->cv.wait_for(lock, std::max(wait, std::chrono::milliseconds(500)),
                                         [&] { return shared_->exited; });
  lock.unlock();
  if (left) {
    reader_->join();
  } else {
    reader_->detach();  // stuck inside libusb: it only holds `shared_`
    g_abandoned.store(true);
  }
  reader_.reset();
}

LiveSource::~LiveSource() { stop_reader(); }

void LiveSource::interrupt() {
  interrupted_ = true;
  std::shared_ptr<Shared> s;
  {
    std::lock_guard lock(shared_mu_);
    s = shared_;
  }
  if (!s) return;
  // Under the mutex: a next() that checked the flag is then already waiting on the cv.
  std::lock_guard lock(s->m);
  s->cv.notify_all();
}

std::optional<Frame> LiveSource::next() {
  std::optional<Clock::time_point> reconnect_until;
  for (;;) {
    std::unique_lock lock(shared_->m);
    bool stalled = false;
    for (;;) {
      if (interrupted_) return std::nullopt;  // the consumer says why it stopped
      if (!shared_->queue.empty()) {
        FrameData d = std::move(shared_->queue.front());
        shared_->queue.pop_front();
        lock.unlock();
        if (reconnect_until) ++stats_.reconnects;
        d.sequence = next_sequence_;
        d.origin.index = static_cast<std::int64_t>(next_sequence_);
        ++next_sequence_;
        ++stats_.frames;
        if (d.rgb) ++stats_.with_rgb;
        return Frame(std::move(d));
      }
      if (shared_->exited) break;
      const auto deadline = shared_->last_depth ? *shared_->last_depth + options_.timeout
                                                : shared_->started + options_.first_frame_timeout;
      if (Clock::now() >= deadline) {
        stalled = true;
        break;
      }
      shared_->cv.wait_until(lock, deadline);
    }
    const bool had_frames = shared_->last_depth.has_value();
    std::string what = shared_->failure;
    lock.unlock();
    if (stalled) {
      ++stats_.stalls;
      const auto waited = had_frames ? options_.timeout : options_.first_frame_timeout;
      what = "Kinect #" + std::to_string(options_.device_index) + " stalled: no depth frame for " +
             std::to_string(waited.count()) + " ms";
    }
    stop_reader();
    stats_.end_reason = what;
    if (options_.on_stall == StallPolicy::kEndOfStream) return std::nullopt;
    if (options_.reconnect) {
      if (!reconnect_until) reconnect_until = Clock::now() + options_.reconnect_window;
      while (Clock::now() < *reconnect_until && device_count() <= options_.device_index &&
             !interrupted_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
      if (Clock::now() < *reconnect_until && !threads_abandoned()) {
        start_reader();
        continue;
      }
      what += " (no stream again within the reconnect window)";
      stats_.end_reason = what;
    }
    throw DeviceError(what);
  }
}

LiveStats LiveSource::stats() const {
  LiveStats s = stats_;
  std::lock_guard lock(shared_->m);
  s.queue_dropped = shared_->dropped;
  return s;
}

}  // namespace unstack
