// The tracker's runtime pieces against hand-computed values: percentiles, RMS scoring, the
// summary, and the frame gate's real-time policy.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "pipeline/runtime/frame_gate.h"
#include "pipeline/runtime/joint_rms.h"
#include "pipeline/runtime/percentiles.h"
#include "pipeline/runtime/run_summary.h"

namespace hmc::pipeline {
namespace {

constexpr int64_t kMs = 1'000'000;
// Half a bin of the histogram, relative.
constexpr double kRel = 0.0026;

TEST(DurationHistogram, NearestRankPercentilesOfOneToHundredMs) {
  DurationHistogram h;
  for (int i = 100; i >= 1; --i) h.add(i * kMs);  // order must not matter
  EXPECT_EQ(h.count(), 100);
  // Nearest rank: p50 is the 50th smallest value, p95 the 95th, p99 the 99th.
  EXPECT_NEAR(h.percentile_ms(50), 50.0, 50.0 * kRel);
  EXPECT_NEAR(h.percentile_ms(95), 95.0, 95.0 * kRel);
  EXPECT_NEAR(h.percentile_ms(99), 99.0, 99.0 * kRel);
  EXPECT_DOUBLE_EQ(h.percentile_ms(100), 100.0);  // clamped to the exact max
  EXPECT_DOUBLE_EQ(h.max_ns(), 100.0 * kMs);
  EXPECT_DOUBLE_EQ(h.min_ns(), 1.0 * kMs);
  EXPECT_NEAR(h.mean_ns(), 50.5 * kMs, 1.0);
}

TEST(DurationHistogram, OutlierOnlyShowsAtTheTop) {
  DurationHistogram h;
  for (int i = 0; i < 99; ++i) h.add(2 * kMs);
  h.add(900 * kMs);
  EXPECT_NEAR(h.percentile_ms(50), 2.0, 2.0 * kRel);
  EXPECT_NEAR(h.percentile_ms(99), 2.0, 2.0 * kRel);  // rank 99 is still a 2 ms sample
  EXPECT_NEAR(h.percentile_ms(99.5), 900.0, 900.0 * kRel);
}

TEST(DurationHistogram, SingleSampleIsExactAndEmptyIsZero) {
  DurationHistogram h;
  EXPECT_EQ(h.percentile_ms(50), 0.0);
  h.add(7 * kMs + 123);
  EXPECT_DOUBLE_EQ(h.percentile_ns(50), 7.0 * kMs + 123);
  h.clear();
  EXPECT_EQ(h.count(), 0);
  EXPECT_EQ(h.percentile_ms(99), 0.0);
}

JointRmsAccumulator::Joints zeros() {
  JointRmsAccumulator::Joints j;
  for (auto& p : j) p.setZero();
  return j;
}

TEST(JointRms, HandComputedTwoFrames) {
  JointRmsAccumulator acc;
  auto truth = zeros();
  auto est = zeros();
  est[model::kHeadJoint] = {0.3, 0.4, 0.0};  // 0.5 m off in frame 1
  acc.add(est, truth);
  est[model::kHeadJoint].setZero();
  est[model::kWristR] = {0.0, 0.0, -0.2};  // 0.2 m off in frame 2
  acc.add(est, truth);
  const RmsReport r = acc.report();
  EXPECT_EQ(r.frames, 2);
  const JointError& head = r.joints[model::kHeadJoint];
  EXPECT_NEAR(head.rms_m, std::sqrt(0.25 / 2), 1e-12);
  EXPECT_NEAR(head.axis_rms_m[0], std::sqrt(0.09 / 2), 1e-12);
  EXPECT_NEAR(head.axis_rms_m[1], std::sqrt(0.16 / 2), 1e-12);
  EXPECT_NEAR(head.axis_rms_m[2], 0.0, 1e-12);
  const JointError& wrist = r.joints[model::kWristR];
  EXPECT_NEAR(wrist.rms_m, std::sqrt(0.04 / 2), 1e-12);
  EXPECT_NEAR(wrist.axis_rms_m[2], std::sqrt(0.04 / 2), 1e-12);
  // Means are over the 8 scored joints.
  EXPECT_NEAR(r.mean_rms_m, (std::sqrt(0.125) + std::sqrt(0.02)) / 8, 1e-12);
  EXPECT_NEAR(r.mean_axis_rms_m[0], std::sqrt(0.045) / 8, 1e-12);
  EXPECT_NEAR(r.mean_axis_rms_m[2], std::sqrt(0.02) / 8, 1e-12);
}

TEST(JointRms, UnknownTruthJointIsSkippedNotCountedAsZero) {
  JointRmsAccumulator acc;
  auto truth = zeros();
  auto est = zeros();
  est[model::kElbowLJoint] = {0.1, 0.0, 0.0};
  acc.add(est, truth);
  truth[model::kElbowLJoint].x() = std::numeric_limits<double>::quiet_NaN();
  acc.add(est, truth);
  const RmsReport r = acc.report();
  EXPECT_EQ(r.joints[model::kElbowLJoint].frames, 1);
  EXPECT_NEAR(r.joints[model::kElbowLJoint].rms_m, 0.1, 1e-12);
  EXPECT_EQ(r.joints[model::kHeadJoint].frames, 2);
}

TEST(RunSummary, JsonHasTheDesignKeysAndNullRmsWithoutTruth) {
  RunSummary s;
  s.frames_in = 10;
  s.frames_processed = 8;
  s.frames_dropped = 2;
  s.fps = 31.5;
  s.filter = "partitioned-qrs";
  s.particles = 400;
  s.cues = "ed,sd,3d";
  Profiler p;
  StageTimes t;
  t.count = kStageCount;
  t.spans[kStageFilter] = {kStageNames[kStageFilter], 0, 4 * kMs, 0};
  p.record(1, t, 1, 1 + 10 * kMs);
  fill_stages(p, s);
  s.latency = Percentiles::of(p.latency());
  const nlohmann::json j = to_json(s);
  for (const char* key : {"frames_in", "frames_processed", "frames_dropped", "fps", "latency_ms",
                          "stages_ms", "filter", "particles", "cues", "rms"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames_dropped"], 2);
  EXPECT_TRUE(j["rms"].is_null());
  ASSERT_TRUE(j["stages_ms"].contains("filter"));
  EXPECT_NEAR(j["stages_ms"]["filter"]["p50"].get<double>(), 4.0, 4.0 * kRel);
  EXPECT_FALSE(j["stages_ms"].contains("overlay"));  // never ran
  EXPECT_NEAR(j["latency_ms"]["p99"].get<double>(), 10.0, 10.0 * kRel);
  const std::string table = format_table(s);
  EXPECT_NE(table.find("dropped 2"), std::string::npos) << table;
  EXPECT_NE(table.find("no truth.csv"), std::string::npos) << table;
}

TEST(RunSummary, RmsSectionPerJoint) {
  RunSummary s;
  JointRmsAccumulator acc;
  auto truth = zeros();
  auto est = zeros();
  est[model::kTorsoJoint] = {0.0, 0.08, 0.0};
  acc.add(est, truth);
  s.rms = acc.report();
  const nlohmann::json j = to_json(s);
  EXPECT_NEAR(j["rms"]["joints"]["torso"]["rms_m"].get<double>(), 0.08, 1e-12);
  EXPECT_NEAR(j["rms"]["joints"]["torso"]["y_m"].get<double>(), 0.08, 1e-12);
  EXPECT_NEAR(j["rms"]["mean_m"].get<double>(), 0.01, 1e-12);
  EXPECT_EQ(j["rms"]["joints"].size(), 8u);
}

// truth.csv that scores nothing (every coordinate NaN, or seqs that match no frame) printed
// 0.0 cm, a perfect score: the table says why instead, and the JSON has null, not 0.
TEST(RunSummary, TruthThatScoresNoJointIsNotAZeroError) {
  RunSummary s;
  JointRmsAccumulator acc;
  auto truth = zeros();
  for (auto& p : truth) p.setConstant(std::numeric_limits<double>::quiet_NaN());
  acc.add(zeros(), truth);
  s.rms = acc.report();
  const std::string table = format_table(s);
  EXPECT_NE(table.find("truth.csv scored no joint in 1 frames"), std::string::npos) << table;
  EXPECT_EQ(table.substr(table.find("RMS error")).find("0.0"), std::string::npos) << table;
  const nlohmann::json j = to_json(s);
  EXPECT_TRUE(j["rms"]["mean_m"].is_null()) << j.dump();
  EXPECT_TRUE(j["rms"]["joints"]["head"]["rms_m"].is_null()) << j.dump();
  s.rms = JointRmsAccumulator().report();  // no frame matched at all
  EXPECT_NE(format_table(s).find("scored no joint in 0 frames"), std::string::npos);
}

// A joint never scored shows "-" beside the scored ones, not 0.0.
TEST(RunSummary, UnscoredJointShowsADash) {
  RunSummary s;
  JointRmsAccumulator acc;
  auto truth = zeros();
  truth[model::kElbowLJoint].setConstant(std::numeric_limits<double>::quiet_NaN());
  auto est = zeros();
  est[model::kHeadJoint] = {0.1, 0.0, 0.0};
  acc.add(est, truth);
  s.rms = acc.report();
  const std::string table = format_table(s);
  EXPECT_NE(table.find("elbow_l                       -        -        -        -"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("head                       10.0     10.0      0.0      0.0"),
            std::string::npos)
      << table;
}

// The downstream holds every admitted frame until the source has offered all its frames: the
// gate must drop the stale ones and keep exactly the newest pending, not queue them.
TEST(FrameGate, LatestWinsDropsStaleFramesWhileDownstreamIsBusy) {
  constexpr int kInFlight = 1;
  constexpr int kFrames = 20;
  FrameGate gate(GatePolicy::kLatestWins,
                 FrameGate::slots_needed(GatePolicy::kLatestWins, kInFlight), kInFlight);
  std::vector<Admission> admitted;
  int last_offered_slot = -1;
  for (int i = 0; i < kFrames; ++i) {
    const std::optional<int> slot = gate.acquire();  // never blocks: a slot is always free
    ASSERT_TRUE(slot.has_value());
    last_offered_slot = *slot;
    if (auto a = gate.offer(*slot)) admitted.push_back(*a);
  }
  ASSERT_EQ(admitted.size(), 1u);  // only the first got in; downstream is still busy
  // The slow stage finishes: the newest frame is admitted at once, with the next ordinal.
  const std::optional<Admission> next = gate.complete(admitted[0].slot);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->slot, last_offered_slot);
  EXPECT_EQ(next->ordinal, 1u);
  EXPECT_FALSE(gate.complete(next->slot).has_value());
  const GateStats s = gate.stats();
  EXPECT_EQ(s.offered, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(s.admitted, 2u);
  EXPECT_EQ(s.dropped, static_cast<uint64_t>(kFrames - 2));
  gate.wait_idle();  // returns: nothing in flight or pending
}

// At the live default of two frames in flight: each complete() hands back the frame that was
// pending at once (no further offer needed), the graph stays full while frames wait, and an
// offer into a graph with room is admitted by offer() itself.
TEST(FrameGate, LatestWinsAdmitsThePendingFrameTheMomentASlotFrees) {
  constexpr int kInFlight = 2;
  FrameGate gate(GatePolicy::kLatestWins,
                 FrameGate::slots_needed(GatePolicy::kLatestWins, kInFlight), kInFlight);
  auto offer_one = [&] {
    const std::optional<int> slot = gate.acquire();
    EXPECT_TRUE(slot.has_value());
    return std::make_pair(*slot, gate.offer(*slot));
  };
  const auto [slot_a, a] = offer_one();
  const auto [slot_b, b] = offer_one();
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(b.has_value());
  const auto [slot_c, c] = offer_one();
  EXPECT_FALSE(c.has_value());  // the graph is full: c waits as the pending frame

  const std::optional<Admission> c_in = gate.complete(a->slot);
  ASSERT_TRUE(c_in.has_value());
  EXPECT_EQ(c_in->slot, slot_c);
  EXPECT_EQ(c_in->ordinal, 2u);
  const auto [slot_d, d] = offer_one();
  EXPECT_FALSE(d.has_value());  // b and c are inside: full again
  const std::optional<Admission> d_in = gate.complete(b->slot);
  ASSERT_TRUE(d_in.has_value());
  EXPECT_EQ(d_in->slot, slot_d);
  EXPECT_EQ(d_in->ordinal, 3u);

  EXPECT_FALSE(gate.complete(c_in->slot).has_value());  // nothing pending: one slot frees
  const auto [slot_e, e] = offer_one();
  ASSERT_TRUE(e.has_value());  // admitted by the offer, not left pending
  EXPECT_EQ(e->slot, slot_e);
  EXPECT_EQ(e->ordinal, 4u);
  EXPECT_FALSE(gate.complete(d_in->slot).has_value());
  EXPECT_FALSE(gate.complete(e->slot).has_value());
  const GateStats s = gate.stats();
  EXPECT_EQ(s.offered, 5u);
  EXPECT_EQ(s.admitted, 5u);
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(s.completed, 5u);
  gate.wait_idle();
}

// Every-frame: a slow consumer thread; nothing is dropped and ordinals run 0..N-1 in order.
TEST(FrameGate, BlockPolicyNeverDropsAndKeepsOrder) {
  constexpr int kInFlight = 2;
  constexpr int kFrames = 50;
  FrameGate gate(GatePolicy::kBlock, FrameGate::slots_needed(GatePolicy::kBlock, kInFlight),
                 kInFlight);
  std::mutex m;
  std::condition_variable cv;
  std::vector<Admission> queue;
  std::vector<uint64_t> seen;
  std::thread consumer([&] {
    while (static_cast<int>(seen.size()) < kFrames) {
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return !queue.empty(); });
      const Admission a = queue.front();
      queue.erase(queue.begin());
      lock.unlock();
      seen.push_back(a.ordinal);
      std::this_thread::yield();  // a consumer slower than the producer
      EXPECT_FALSE(gate.complete(a.slot).has_value());
    }
  });
  int max_queued = 0;
  for (int i = 0; i < kFrames; ++i) {
    const std::optional<int> slot = gate.acquire();
    ASSERT_TRUE(slot.has_value());
    const std::optional<Admission> a = gate.offer(*slot);
    ASSERT_TRUE(a.has_value());
    std::lock_guard lock(m);
    queue.push_back(*a);
    max_queued = std::max(max_queued, static_cast<int>(queue.size()));
    cv.notify_one();
  }
  consumer.join();
  gate.wait_idle();
  EXPECT_LE(max_queued, kInFlight);  // offer() blocked instead of letting more in
  const GateStats s = gate.stats();
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(s.admitted, static_cast<uint64_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(seen[i], static_cast<uint64_t>(i));
}

TEST(FrameGate, CloseWakesABlockedAcquire) {
  FrameGate gate(GatePolicy::kBlock, 2, 1);
  ASSERT_TRUE(gate.acquire().has_value());
  ASSERT_TRUE(gate.acquire().has_value());
  std::atomic<bool> returned{false};
  std::thread t([&] {
    EXPECT_FALSE(gate.acquire().has_value());  // no free slot: blocks until close()
    returned = true;
  });
  gate.close();
  t.join();
  EXPECT_TRUE(returned);
}

TEST(Profiler, TraceHasOneSlicePerStageAndFlowEvents) {
  Profiler p(4);
  StageTimes t;
  t.count = kStageCount;
  t.spans[kStageSource] = {kStageNames[kStageSource], 1000, 2000, kSourceThreadId};
  t.spans[kStageFilter] = {kStageNames[kStageFilter], 3000, 9000, 1};
  p.record(7, t, 1000, 9000);
  const std::string file = ::testing::TempDir() + "/trace_test.json";
  p.write_trace(file);
  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in);
  int slices = 0, flows = 0;
  for (const auto& e : j["traceEvents"]) {
    if (e["ph"] == "X") {
      ++slices;
      EXPECT_EQ(e["args"]["seq"], 7);
    }
    if (e["ph"] == "s" || e["ph"] == "f") ++flows;
  }
  EXPECT_EQ(slices, 2);
  EXPECT_EQ(flows, 2);
}

}  // namespace
}  // namespace hmc::pipeline
