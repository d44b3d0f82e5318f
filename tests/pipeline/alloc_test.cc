// The per-frame work of the tracker's own pieces allocates nothing once warmed up: profiler,
// histograms, RMS, the frame gate, the pose JSON formatter and the live view's push (DESIGN.md:
// real-time code allocates nothing per frame). Counts every operator new made on the test's own
// thread: the live view's server thread starts and logs on its own schedule and is not per-frame
// work.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "pipeline/live_view/live_view.h"
#include "pipeline/runtime/frame_gate.h"
#include "pipeline/runtime/joint_rms.h"
#include "pipeline/runtime/profiler.h"
#include "pipeline/tracker/pose_output.h"

namespace {
std::atomic<long> allocations{0};
thread_local bool counted_thread = false;
}  // namespace

void* operator new(std::size_t n) {
  if (counted_thread) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hmc::pipeline {
namespace {

TEST(NoAllocationPerFrame, ProfilerGateRmsAndPoseJson) {
  counted_thread = true;
  constexpr int kFrames = 200;
  Profiler profiler(kFrames + 1);
  FrameGate gate(GatePolicy::kLatestWins, FrameGate::slots_needed(GatePolicy::kLatestWins, 2), 2);
  JointRmsAccumulator rms;
  JointRmsAccumulator::Joints joints;
  for (auto& j : joints) j.setConstant(0.1);
  PoseRecord record;
  record.status = pf::TrackStatus::kTracking;
  fmt::memory_buffer json;
  StageTimes times;
  times.count = kStageCount;
  for (int i = 0; i < kStageCount; ++i) times.spans[i] = {kStageNames[i], 10, 20 + i, 0};

  const auto one_frame = [&](int i) {
    const std::optional<int> slot = gate.acquire();
    ASSERT_TRUE(slot.has_value());
    if (auto a = gate.offer(*slot)) gate.complete(a->slot);
    profiler.record(static_cast<uint64_t>(i), times, 1000, 1000 + 1000 * i);
    rms.add(joints, joints);
    record.seq = static_cast<uint64_t>(i);
    record.state[0] = 0.001 * i;
    format_pose_json(record, json);
  };
  one_frame(0);  // warm-up: the JSON buffer grows to one line
  const long before = allocations.load();
  for (int i = 1; i <= kFrames; ++i) one_frame(i);
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_EQ(profiler.latency().count(), kFrames + 1);  // the work did happen
  EXPECT_GT(json.size(), 100u);
}

// The tracker's side of --http: handing status and a same-sized frame to the view's slot.
TEST(NoAllocationPerFrame, LiveViewPush) {
  counted_thread = true;
  LiveView view(LiveViewAddress::parse("127.0.0.1:0"));
  cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(10, 20, 30));
  LiveStatus status;
  status.status = pf::TrackStatus::kTracking;
  view.push(status, &frame);  // warm-up: the slot's image is allocated once
  const long before = allocations.load();
  for (int i = 1; i <= 200; ++i) {
    status.seq = static_cast<uint64_t>(i);
    frame.at<cv::Vec3b>(0, 0)[0] = static_cast<uchar>(i);
    view.push(status, &frame);
    view.push(status, nullptr);
  }
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_EQ(view.stats().frames_pushed, 201u);
}

}  // namespace
}  // namespace hmc::pipeline
