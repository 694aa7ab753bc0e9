// LiveSource over libfreenect's sync API. See the header for the threading and watchdog contract.
//
// Two detached reader threads per connection, each holding a shared_ptr to `Shared` so that a
// reader blocked forever inside libfreenect never touches freed memory of ours:
//  - the depth reader blocks in freenect_sync_get_depth (11-bit), then reads the tilt state, pairs
//    the newest RGB image by device time and queues the frame;
//  - the RGB reader blocks in freenect_sync_get_video and keeps only the newest image.
// A reader that sees `stop` after its call returns leaves; `running` counts readers still inside.
#include <libfreenect.h>
#include <libfreenect_sync.h>

#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <future>
#include <mutex>
#include <string>
#include <thread>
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
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Calls freenect_sync_stop, waiting at most `wait` for it (it joins libfreenect's USB thread,
/// which may itself be stuck). False when it did not return in time (the helper is abandoned).
bool sync_stop_bounded(std::chrono::milliseconds wait) {
  auto done = std::make_shared<std::promise<void>>();
  auto future = done->get_future();
  std::thread([done] {
    freenect_sync_stop();
    done->set_value();
  }).detach();
  if (future.wait_for(wait) == std::future_status::ready) return true;
  g_abandoned.store(true);
  return false;
}

}  // namespace

struct LiveSource::Shared {
  std::mutex m;
  std::condition_variable cv;
  std::deque<FrameData> queue;  // read, not yet taken by next(); oldest first
  std::uint64_t dropped = 0;
  std::optional<RgbImage> rgb;  // newest RGB image and its stamps
  std::uint32_t rgb_device_time = 0;
  double rgb_host_time = 0.0;
  std::string error;            // a reader's fatal error, reported by next()
  bool stop = false;
  int running = 0;
  Clock::time_point started = Clock::now();
  std::optional<Clock::time_point> last_depth;
};

namespace {

void depth_reader(std::shared_ptr<LiveSource::Shared> s, LiveOptions o) {
  const auto tolerance_ticks = static_cast<std::int64_t>(o.pair_tolerance_s * kTicksPerSecond);
  const std::size_t capacity = std::max<std::size_t>(1, o.queue_capacity);
  while (true) {
    void* depth = nullptr;
    std::uint32_t ts = 0;
    const int rc = freenect_sync_get_depth(&depth, &ts, o.device_index, FREENECT_DEPTH_11BIT);
    const double host = unix_now();
    std::optional<AccelSample> accel;
    if (rc == 0 && o.accel) {
      freenect_raw_tilt_state* tilt = nullptr;
      if (freenect_sync_get_tilt_state(&tilt, o.device_index) == 0 && tilt != nullptr) {
        accel = AccelSample{tilt->accelerometer_x, tilt->accelerometer_y, tilt->accelerometer_z,
                            tilt->tilt_angle, static_cast<std::uint8_t>(tilt->tilt_status), host};
      }
    }
    std::lock_guard lock(s->m);
    if (s->stop) break;
    if (rc != 0 || depth == nullptr) {
      s->error = "libfreenect could not read depth from Kinect #" +
                 std::to_string(o.device_index) + " (unplugged?)";
      break;
    }
    const auto* px = static_cast<const std::uint16_t*>(depth);
    FrameData d;
    d.host_time = host;
    d.depth_device_time = ts;
    d.raw_disparity = DisparityImage(kWidth, kHeight, std::vector<std::uint16_t>(px, px + kWidth * kHeight));
    if (s->rgb) {
      const auto gap = static_cast<std::int32_t>(ts - s->rgb_device_time);  // modulo 2^32
      if (std::abs(static_cast<std::int64_t>(gap)) <= tolerance_ticks) {
        d.rgb = s->rgb;
        d.rgb_device_time = s->rgb_device_time;
        d.rgb_host_time = s->rgb_host_time;
      }
    }
    d.accel = accel;
    d.origin.source = "freenect";
    if (s->queue.size() >= capacity) {
      s->queue.pop_front();
      ++s->dropped;
    }
    s->queue.push_back(std::move(d));
    s->last_depth = Clock::now();
    s->cv.notify_all();
  }
  --s->running;
  s->cv.notify_all();
}

void rgb_reader(std::shared_ptr<LiveSource::Shared> s, LiveOptions o) {
  while (true) {
    void* video = nullptr;
    std::uint32_t ts = 0;
    const int rc = freenect_sync_get_video(&video, &ts, o.device_index, FREENECT_VIDEO_RGB);
    const double host = unix_now();
    std::optional<RgbImage> image;
    if (rc == 0 && video != nullptr) {
      const auto* px = static_cast<const Rgb8*>(video);
      image = RgbImage(kWidth, kHeight, std::vector<Rgb8>(px, px + kWidth * kHeight));
    }
    std::lock_guard lock(s->m);
    if (s->stop) break;
    if (!image) {
      // Depth is what the pipeline needs; a lost RGB stream only means unpaired frames.
      break;
    }
    s->rgb = std::move(image);
    s->rgb_device_time = ts;
    s->rgb_host_time = host;
  }
  --s->running;
  s->cv.notify_all();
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
  start_readers();
}

void LiveSource::start_readers() {
  shared_ = std::make_shared<Shared>();
  shared_->running = options_.rgb ? 2 : 1;
  std::thread(depth_reader, shared_, options_).detach();
  if (options_.rgb) std::thread(rgb_reader, shared_, options_).detach();
}

bool LiveSource::stop_readers(std::chrono::milliseconds wait) {
  std::unique_lock lock(shared_->m);
  if (shared_->stop) return shared_->running == 0;  // already stopped (or abandoned)
  shared_->stop = true;
  const bool left =
      shared_->cv.wait_for(lock, wait, [&] { return shared_->running == 0; });
  lock.unlock();
  if (!left) {
    // A reader is blocked inside libfreenect: it cannot be joined. It only holds `shared_`.
    g_abandoned.store(true);
    return false;
  }
  return sync_stop_bounded(wait);
}

LiveSource::~LiveSource() {
  // A frame is due every ~33 ms, so readers that are not stalled leave well within the timeout.
  (void)stop_readers(options_.timeout);
}

std::optional<Frame> LiveSource::next() {
  auto first_wait = options_.first_frame_timeout;
  for (;;) {
    std::unique_lock lock(shared_->m);
    for (;;) {
      if (!shared_->queue.empty()) {
        FrameData d = std::move(shared_->queue.front());
        shared_->queue.pop_front();
        lock.unlock();
        d.sequence = next_sequence_;
        d.origin.index = static_cast<std::int64_t>(next_sequence_);
        ++next_sequence_;
        ++stats_.frames;
        if (d.rgb) ++stats_.with_rgb;
        return Frame(std::move(d));
      }
      if (!shared_->error.empty()) break;
      const auto deadline = shared_->last_depth ? *shared_->last_depth + options_.timeout
                                                : shared_->started + first_wait;
      if (Clock::now() >= deadline) break;
      shared_->cv.wait_until(lock, deadline);
    }
    const std::string error = shared_->error;
    const bool had_frames = shared_->last_depth.has_value();
    lock.unlock();
    if (error.empty()) ++stats_.stalls;
    const auto waited = had_frames ? options_.timeout : first_wait;
    const std::string what =
        error.empty() ? "Kinect #" + std::to_string(options_.device_index) + " stalled: no depth "
                            "frame for " + std::to_string(waited.count()) + " ms"
                      : error;
    (void)stop_readers(std::chrono::milliseconds(0));  // stalled readers: abandoned at once
    if (options_.reconnect) {
      const auto until = Clock::now() + options_.reconnect_window;
      // libfreenect's sync state must be torn down before it can open the device again.
      if (sync_stop_bounded(options_.timeout)) {
        while (Clock::now() < until && device_count() <= options_.device_index) {
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
        if (Clock::now() < until) {
          dropped_before_ += shared_->dropped;
          ++stats_.reconnects;
          start_readers();
          first_wait = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
          continue;
        }
      }
    }
    if (error.empty() && options_.on_stall == StallPolicy::kEndOfStream) return std::nullopt;
    throw DeviceError(what);
  }
}

LiveStats LiveSource::stats() const {
  LiveStats s = stats_;
  std::lock_guard lock(shared_->m);
  s.queue_dropped = dropped_before_ + shared_->dropped;
  return s;
}

}  // namespace unstack
