// The live Kinect v1 source: libfreenect's async API in a reader thread, behind a watchdog.
//
// Threading: LiveSource owns one reader thread that runs libfreenect's event loop
// (freenect_process_events_timeout, 100 ms slices) and copies each depth / RGB buffer inside the
// callbacks, in that thread, so no libfreenect buffer is ever read after libfreenect may reuse
// it. next() is called from one consumer thread at a time.
// Why not the sync API: it has no timeout, and under Debian's fakenect its USB thread tears the
// buffers down right after the last frame while a reader may still be copying one (seen here as a
// segfault in about one run of three). The async loop returns instead (-1 at the end of a
// recording) and never blocks for longer than a slice.
// Watchdog: no depth frame for `LiveOptions::timeout` is a stall (a Kinect that stopped
// streaming); the event loop failing (unplugged; the end of a fakenect recording) ends the stream
// at once. If the reader ever fails to come back within the timeout after being told to stop
// (stuck inside libusb), it is detached and `threads_abandoned()` becomes true: the process must
// then end with std::_Exit after flushing its outputs. The CLI does exactly that.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "unstack/core/calibration.hpp"
#include "unstack/io/source.hpp"

namespace unstack {

/// What a stall (no depth frame for `timeout`) or a failed event loop means.
enum class StallPolicy : std::uint8_t {
  kError,        ///< next() throws DeviceError (a real Kinect that stopped or was unplugged)
  kEndOfStream,  ///< next() returns nothing (fakenect at the end of its recording)
};

struct LiveOptions {
  int device_index = 0;
  /// Watchdog: no depth frame for this long is a stall. The Kinect gives one every ~33 ms.
  std::chrono::milliseconds timeout{1000};
  /// Allowance for the first frame (a real Kinect takes a second or two to start streaming).
  std::chrono::milliseconds first_frame_timeout{5000};
  StallPolicy on_stall = StallPolicy::kError;
  /// On a stall or a failed event loop (kError policy only), close libfreenect and open the
  /// device again, retrying for up to `reconnect_window` (counted in LiveStats::reconnects).
  bool reconnect = false;
  std::chrono::milliseconds reconnect_window{10000};
  bool rgb = true;
  bool accel = true;
  /// RGB is attached to a depth frame when the device timestamps differ by at most this many
  /// seconds (the counter runs at ~60 MHz and wraps; the difference is taken modulo 2^32).
  double pair_tolerance_s = 0.05;
  /// Frames read but not yet taken by next(); when full, the oldest is dropped and counted.
  std::size_t queue_capacity = 2;
  Calibration calibration = Calibration::nyu_default();
};

/// Counters, all since construction.
struct LiveStats {
  std::uint64_t frames = 0;         ///< depth frames yielded by next()
  std::uint64_t with_rgb = 0;       ///< of those, with an RGB image paired in time
  std::uint64_t queue_dropped = 0;  ///< read but dropped because next() was not called in time
  std::uint64_t stalls = 0;
  std::uint64_t reconnects = 0;
  /// Why next() returned nothing or threw, e.g. "end of the fakenect recording"; empty before.
  std::string end_reason;
};

class LiveSource final : public FrameSource {
 public:
  /// Checks that libfreenect sees a Kinect at `options.device_index` and starts the reader.
  /// Throws DeviceError ("no Kinect found ...") when there is none; nothing is left running then.
  explicit LiveSource(LiveOptions options);
  /// Stops the reader: joins it when it comes back within the timeout, else abandons it.
  ~LiveSource() override;
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;

  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  /// The oldest unread frame (raw 11-bit disparity on the depth grid, RGB and accelerometer when
  /// available), blocking at most the watchdog timeout. On a stall: reconnects if asked, then
  /// throws DeviceError (StallPolicy::kError) or returns nothing (kEndOfStream). Throws
  /// DeviceError when libfreenect reports a read error.
  std::optional<Frame> next() override;
  /// Wakes a next() waiting for a frame (a stalled Kinect): it returns nothing at once, and so
  /// does every later call (stats().end_reason stays as it was: the consumer knows why it stopped).
  void interrupt() override;
  [[nodiscard]] LiveStats stats() const;

  /// Number of Kinects libfreenect sees (0 when it cannot even initialise).
  static int device_count();
  /// True when this process has run under Debian's fakenect (FAKENECT_PATH is set).
  static bool under_fakenect();
  /// True once any LiveSource has abandoned a reader blocked inside libfreenect: end the process
  /// with std::_Exit (see the header comment).
  static bool threads_abandoned();

  /// Implementation detail: the state the reader thread shares with the source (live_source.cpp).
  struct Shared;

 private:
  void start_reader();
  void stop_reader();  // joins, or detaches after `timeout` (then threads_abandoned())

  LiveOptions options_;
  SourceInfo info_;
  std::shared_ptr<Shared> shared_;  // shared with the reader thread, which may outlive *this
  std::unique_ptr<std::thread> reader_;
  std::uint64_t next_sequence_ = 0;
  LiveStats stats_;
  std::atomic<bool> interrupted_{false};
  std::mutex shared_mu_;  // guards replacing shared_ against interrupt()
};

}  // namespace unstack
