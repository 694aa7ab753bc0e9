// Stages and their composition.
//
// A stage is a plain object with a name and one processing call, `process(FrameContext&)`, and a
// compile-time flag saying whether it keeps state across frames:
//
//   struct SegmentStage {
//     static constexpr bool kStateful = true;          // sees every frame, in order, one at a time
//     std::string_view name() const { return "segment"; }
//     void process(FrameContext& ctx);                 // reads ctx.at<RegisteredDepth>(), puts ...
//   };
//   Pipeline p; p.add(DepthStage(calib)).add(SegmentStage(cfg));   // one line per stage
//
// Contracts:
//  - Stateless stages (kStateful == false) may be called concurrently on different frames from
//    different threads: process must not change the stage (make it const) or anything shared.
//  - Stateful stages are called by one thread at a time, with frames in admission order, and no
//    frame is skipped once admitted (the runners drop frames only before admission).
//  - A stage owns no threads and does no timing: the runners time every call (profile.hpp). The
//    one exception is BackgroundStage (background_stage.hpp), which runs a sub-pipeline as a task
//    in the runner's arena and times its calls itself (FrameContext::add_timing); a stage with a
//    `drain()` member is drained by the runner after the last frame.
//  - A stage reads the frame and earlier stages' outputs from the context and adds its own
//    outputs (put) and event fields (event()); it never changes a value another stage put.
#pragma once

#include <any>
#include <chrono>
#include <concepts>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeindex>
#include <utility>
#include <vector>

#include "unstack/core/frame.hpp"

namespace unstack::pipeline {

using Clock = std::chrono::steady_clock;

/// One frame on its way through the stages, with every stage's outputs so far.
/// Threading: handed from stage to stage by the runner; never touched by two threads at once.
class FrameContext {
 public:
  /// `admitted`: number in admission order (0, 1, 2, ... without gaps); `born`: when the source
  /// yielded the frame (steady clock), the start of the capture-to-output latency.
  FrameContext(Frame frame, std::uint64_t admitted, Clock::time_point born)
      : frame_(std::move(frame)), admitted_(admitted), born_(born) {}

  [[nodiscard]] const Frame& frame() const noexcept { return frame_; }
  [[nodiscard]] std::uint64_t admitted() const noexcept { return admitted_; }
  [[nodiscard]] Clock::time_point born() const noexcept { return born_; }

  /// Stores a stage output, one per type. Throws std::logic_error when that type is already there
  /// (outputs are written once).
  template <class T>
  void put(T value) {
    if (find(typeid(T)) != nullptr) {
      throw std::logic_error(std::string("FrameContext: output already set: ") + typeid(T).name());
    }
    slots_.emplace_back(std::type_index(typeid(T)), std::any(std::move(value)));
  }
  /// The output of type T, or nullptr when no stage put one.
  template <class T>
  [[nodiscard]] const T* get() const {
    const std::any* a = find(typeid(T));
    return a ? std::any_cast<T>(a) : nullptr;
  }
  /// The output of type T; throws std::logic_error naming the type when it is absent (a stage
  /// composed before the one producing it).
  template <class T>
  [[nodiscard]] const T& at() const {
    const T* v = get<T>();
    if (v == nullptr) {
      throw std::logic_error(std::string("FrameContext: missing output ") + typeid(T).name());
    }
    return *v;
  }

  /// Fields this frame's output event carries (JSON lines, output.hpp). Stages add their own keys.
  [[nodiscard]] nlohmann::json& event() noexcept { return event_; }
  [[nodiscard]] const nlohmann::json& event() const noexcept { return event_; }

  /// A stage that made a new plan for this frame says so (counted as a re-plan).
  void mark_replan() noexcept { replanned_ = true; }
  [[nodiscard]] bool replanned() const noexcept { return replanned_; }

  /// Adds to a named run counter (e.g. "cache_hits"); the runner sums them over the run
  /// (RunResult::counters, the --stats JSON).
  void count(std::string_view name, std::uint64_t n = 1) {
    for (auto& [k, v] : counters_) {
      if (k == name) {
        v += n;
        return;
      }
    }
    counters_.emplace_back(std::string(name), n);
  }
  [[nodiscard]] const std::vector<std::pair<std::string, std::uint64_t>>& counters() const noexcept {
    return counters_;
  }

  /// A stage call made for this frame's outputs outside the runner's own timing (a background
  /// sub-pipeline): the runner hands it to the profiler as a row and trace track of its own.
  struct Timing {
    std::string name;
    std::uint64_t frame = 0;     ///< sequence number of the frame the call worked on
    std::uint64_t admitted = 0;  ///< its admission number
    Clock::time_point begin, end;
  };
  void add_timing(Timing t) { timings_.push_back(std::move(t)); }
  [[nodiscard]] const std::vector<Timing>& timings() const noexcept { return timings_; }

  /// A frame that carries a plan made from an earlier frame (a background re-segmentation) says
  /// when that frame was captured: the re-plan latency runs from there (RunResult::replan_latency).
  void set_plan_born(Clock::time_point t) noexcept { plan_born_ = t; }
  [[nodiscard]] Clock::time_point plan_born() const noexcept { return plan_born_.value_or(born_); }

  /// Set by the runner just before the sink: milliseconds from capture to output.
  void set_latency_ms(double ms) noexcept { latency_ms_ = ms; }
  [[nodiscard]] double latency_ms() const noexcept { return latency_ms_; }

 private:
  [[nodiscard]] const std::any* find(const std::type_info& t) const {
    for (const auto& [type, value] : slots_) {
      if (type == std::type_index(t)) return &value;
    }
    return nullptr;
  }
  Frame frame_;
  std::uint64_t admitted_;
  Clock::time_point born_;
  std::vector<std::pair<std::type_index, std::any>> slots_;
  nlohmann::json event_ = nlohmann::json::object();
  bool replanned_ = false;
  std::vector<std::pair<std::string, std::uint64_t>> counters_;
  std::vector<Timing> timings_;
  std::optional<Clock::time_point> plan_born_;
  double latency_ms_ = 0.0;
};

template <class S>
concept Stage = requires(S& s, const S& cs, FrameContext& ctx) {
  { cs.name() } -> std::convertible_to<std::string_view>;
  s.process(ctx);
  { S::kStateful } -> std::convertible_to<bool>;
};

/// A stage with its type erased, as the runners hold it.
struct StageSlot {
  std::string name;
  bool stateful = false;
  std::function<void(FrameContext&)> process;  // shares ownership of the stage object
  std::function<void()> drain;                 // empty unless the stage has drain()
};

/// An ordered list of stages. Copies share the stage objects (and so their state): build a fresh
/// Pipeline for each run that must start from a clean state.
class Pipeline {
 public:
  template <Stage S>
  Pipeline& add(S stage) {
    auto owned = std::make_shared<S>(std::move(stage));
    std::string name(std::as_const(*owned).name());
    for (const auto& s : stages_) {
      if (s.name == name) throw std::invalid_argument("Pipeline: two stages named " + name);
    }
    std::function<void()> drain;
    if constexpr (requires { owned->drain(); }) drain = [owned] { owned->drain(); };
    stages_.push_back({std::move(name), static_cast<bool>(S::kStateful),
                       [owned](FrameContext& ctx) { owned->process(ctx); }, std::move(drain)});
    return *this;
  }
  [[nodiscard]] const std::vector<StageSlot>& stages() const noexcept { return stages_; }

 private:
  std::vector<StageSlot> stages_;
};

}  // namespace unstack::pipeline
