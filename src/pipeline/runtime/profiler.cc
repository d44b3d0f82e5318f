#include "pipeline/runtime/profiler.h"

#include <fmt/format.h>
#include <fmt/os.h>

#include <algorithm>
#include <limits>
#include <set>
#include <stdexcept>

namespace hmc::pipeline {

Profiler::Profiler(int trace_capacity_frames) {
  trace_.reserve(static_cast<std::size_t>(std::max(trace_capacity_frames, 0)));
}

void Profiler::record(uint64_t seq, const StageTimes& stages, int64_t t_capture_ns,
                      int64_t t_estimate_ns) {
  for (int i = 0; i < std::min(stages.count, static_cast<int>(kStageCount)); ++i) {
    const StageSpan& s = stages.spans[i];
    if (s.stage == nullptr) continue;
    stages_[i].add(s.end_ns - s.begin_ns);
  }
  if (t_estimate_ns > 0 && t_capture_ns > 0) {
    latency_.add(t_estimate_ns - t_capture_ns);
    window_latency_.add(t_estimate_ns - t_capture_ns);
  }
  if (trace_.size() < trace_.capacity()) {
    trace_.push_back(TraceFrame{seq, stages});
  } else if (trace_.capacity() > 0) {
    ++trace_overflow_;
  }
}

void Profiler::write_trace(const std::filesystem::path& file) const {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) {
    throw std::runtime_error("cannot write the trace to " + file.string() +
                             "; check that the directory exists and is writable");
  }
  int64_t t0 = std::numeric_limits<int64_t>::max();
  std::set<uint32_t> threads;
  for (const TraceFrame& tf : trace_) {
    for (int i = 0; i < tf.stages.count; ++i) {
      const StageSpan& s = tf.stages.spans[i];
      if (s.stage == nullptr) continue;
      t0 = std::min(t0, s.begin_ns);
      threads.insert(s.thread);
    }
  }
  const auto us = [&](int64_t ns) { return static_cast<double>(ns - t0) * 1e-3; };
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "{{\"displayTimeUnit\":\"ms\",\"traceEvents\":[\n");
  bool first = true;
  const auto sep = [&] {
    if (!first) fmt::format_to(std::back_inserter(out), ",\n");
    first = false;
  };
  fmt::format_to(std::back_inserter(out),
                 "{{\"name\":\"process_name\",\"ph\":\"M\",\"pid\":1,\"args\":{{\"name\":"
                 "\"hmc-track\"}}}}");
  first = false;
  for (const uint32_t t : threads) {
    sep();
    const std::string name =
        t == kSourceThreadId ? std::string("source") : fmt::format("tbb worker {}", t);
    fmt::format_to(std::back_inserter(out),
                   "{{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":{},\"args\":{{"
                   "\"name\":\"{}\"}}}}",
                   t, name);
  }
  for (const TraceFrame& tf : trace_) {
    // Flow order follows the stages' start times, so the arrow runs through the frame.
    std::array<int, StageTimes::kCapacity> order{};
    int n = 0;
    for (int i = 0; i < tf.stages.count; ++i) {
      if (tf.stages.spans[i].stage != nullptr) order[n++] = i;
    }
    std::sort(order.begin(), order.begin() + n, [&](int a, int b) {
      return tf.stages.spans[a].begin_ns < tf.stages.spans[b].begin_ns;
    });
    for (int k = 0; k < n; ++k) {
      const StageSpan& s = tf.stages.spans[order[k]];
      sep();
      fmt::format_to(
          std::back_inserter(out),
          "{{\"name\":\"{}\",\"cat\":\"stage\",\"ph\":\"X\",\"ts\":{:.3f},\"dur\":{:.3f},"
          "\"pid\":1,\"tid\":{},\"args\":{{\"seq\":{}}}}}",
          s.stage, us(s.begin_ns), std::max(0.0, us(s.end_ns) - us(s.begin_ns)), s.thread, tf.seq);
      if (n < 2) continue;
      // A flow event binds to the slice enclosing its timestamp on its thread: use the middle.
      const char* phase = k == 0 ? "s" : (k == n - 1 ? "f" : "t");
      sep();
      fmt::format_to(std::back_inserter(out),
                     "{{\"name\":\"frame\",\"cat\":\"frame\",\"ph\":\"{}\",{}\"id\":{},"
                     "\"ts\":{:.3f},\"pid\":1,\"tid\":{}}}",
                     phase, k == n - 1 ? "\"bp\":\"e\"," : "", tf.seq,
                     0.5 * (us(s.begin_ns) + us(s.end_ns)), s.thread);
    }
    if (out.size() > (1 << 20)) {
      std::fwrite(out.data(), 1, out.size(), f);
      out.clear();
    }
  }
  fmt::format_to(std::back_inserter(out), "\n]}}\n");
  std::fwrite(out.data(), 1, out.size(), f);
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) {
    throw std::runtime_error("error while writing the trace to " + file.string());
  }
}

}  // namespace hmc::pipeline
