#include "pipeline/tracker/tracker.h"

#include <spdlog/spdlog.h>
#include <tbb/flow_graph.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "core/clock.h"
#include "core/files.h"
#include "model/projector.h"
#include "model/stereo_rig.h"
#include "pf/core/estimate.h"
#include "pf/filters/filter.h"
#include "pipeline/gaze/gaze_controller.h"
#include "pipeline/live_view/live_view.h"
#include "pipeline/runtime/frame_gate.h"
#include "pipeline/runtime/joint_rms.h"
#include "pipeline/runtime/profiler.h"
#include "pipeline/tracker/appearance_stage.h"
#include "pipeline/tracker/cue_stages.h"
#include "pipeline/tracker/overlay_writer.h"
#include "pipeline/tracker/pose_output.h"
#include "pipeline/tracker/pose_refiner.h"
#include "pipeline/tracker/proposal_stage.h"
#include "pipeline/tracker/track_monitor.h"

namespace hmc::pipeline {

namespace {

namespace flow = tbb::flow;

/// One frame's buffers, from capture to the last sink. Sized once, reused for every frame.
struct FrameSlot {
  int index = 0;
  uint64_t ordinal = 0;
  StereoFrame raw;
  cues::PreprocessedFrame pre;
  cues::EdgeMeasurement ed;
  cues::SkinMeasurement sd;
  cues::Blobs3DMeasurement blobs3d;
  cues::ColourMeasurement colour;
  cues::PersonMeasurement person;
  cues::Silhouette silhouette;  ///< of `person`'s best region
  ProposalSet proposals;
  model::Pose body_pose;
  PoseRecord pose;
  /// The filter's own estimate, before refinement: what the appearance is learnt from, so
  /// that the refiner never feeds back into the filter.
  model::State filter_state = model::State::Zero();
  AppearanceUpdate appearance;
  StageTimes stages;
  /// Set by the first stage that fails; parallel siblings may race to set it.
  std::atomic<bool> failed{false};
  std::string error;
};

using Slot = FrameSlot*;

/// The arena slot of the calling TBB worker (0..threads-1).
uint32_t current_thread_id() {
  const int index = tbb::this_task_arena::current_thread_index();
  return index >= 0 ? static_cast<uint32_t>(index) : kSourceThreadId;
}

/// Stamps one stage's span into its own fixed entry of the frame's StageTimes.
class SpanScope {
 public:
  SpanScope(StageTimes& times, StageId id, uint32_t thread = current_thread_id())
      : span_(times.spans[id]) {
    span_.stage = kStageNames[id];
    span_.thread = thread;
    span_.begin_ns = monotonic_now_ns();
  }
  ~SpanScope() { span_.end_ns = monotonic_now_ns(); }
  SpanScope(const SpanScope&) = delete;
  SpanScope& operator=(const SpanScope&) = delete;

 private:
  StageSpan& span_;
};

}  // namespace

struct Tracker::Impl {
  Impl(const TrackerConfig& cfg, std::unique_ptr<drivers::StereoSource> src,
       const TrackerOptions& opts, const std::vector<drivers::TruthRow>* truth_rows);

  void build_graph();
  void capture_loop(std::string& source_error);
  /// Warns once when the skin or colour cues are on and the input has no colour.
  void warn_if_colour_cues_see_grey(const StereoFrame& frame) const;
  void submit(const Admission& admission);

  /// Runs `body` as stage `id` of `slot` unless an earlier stage failed; a throw fails the frame.
  template <typename Body>
  void run_stage(FrameSlot& slot, StageId id, Body&& body) {
    if (slot.failed.load(std::memory_order_acquire)) return;
    SpanScope span(slot.stages, id);
    try {
      body();
    } catch (const std::exception& e) {
      bool expected = false;
      if (slot.failed.compare_exchange_strong(expected, true)) {
        slot.error = std::string(kStageNames[id]) + ": " + e.what();
      }
    }
  }

  /// Points the likelihood at the frame's measurements and makes the frame's proposals.
  void propose(FrameSlot& slot);
  void filter_step(FrameSlot& slot);
  // Moves the estimate (state and joints) to the refiner's optimum against the person
  // region `candidate` of the frame, whose camera pose is T_C_W.
  void refine_estimate(FrameSlot& slot, int candidate, const Eigen::Isometry3d& T_C_W);
  void learn_appearance(FrameSlot& slot);
  void write_pose(FrameSlot& slot);
  void draw_overlay(FrameSlot& slot);
  void steer_gaze(FrameSlot& slot);
  void publish_view(FrameSlot& slot);
  void score_truth(FrameSlot& slot);
  void finish(FrameSlot& slot);

  TrackerConfig config;
  TrackerOptions options;
  std::unique_ptr<drivers::StereoSource> source;
  const std::vector<drivers::TruthRow>* truth;

  // Model and geometry (immutable, shared by all stages).
  model::BodyModel body;
  model::StereoRig rig;
  model::Projector projector;

  // Stages (plain classes from the cues and pf modules and beside this file).
  CueStages stages;
  ProposalStage proposal_stage;
  std::unique_ptr<pf::Filter> filter;
  std::unique_ptr<pf::ParticleSet> particles;
  pf::Proposal prior;
  // Checks that the estimate stands on one of the person regions (CueStages::process_person).
  TrackMonitor monitor;
  // Refines an estimate on a person region against that region in depth.
  PoseRefiner refiner;
  RefineOutput refined;
  model::State last_state = model::State::Zero();
  bool filter_initialised = false;
  // The colour reference and the person's skin, learnt from the estimates.
  AppearanceStage appearance;

  // Outputs.
  std::unique_ptr<PoseFileWriter> pose_file;
  std::unique_ptr<UdpPublisher> publisher;
  std::unique_ptr<OverlayWriter> overlay;
  std::unique_ptr<GazeController> gaze;
  std::atomic<uint64_t> gaze_commands{0};
  // --http: the view stage draws with its own painter and pose (the overlay stage runs beside
  // it on the same slot); finish() leaves the run's counters in view_status for it.
  std::unique_ptr<LiveView> live_view;
  std::unique_ptr<OverlayPainter> view_painter;
  model::Pose view_pose;
  std::mutex view_status_mutex;
  LiveStatus view_status;
  uint64_t view_errors = 0;
  fmt::memory_buffer pose_json;
  Profiler profiler;
  JointRmsAccumulator rms;

  // Run state.
  std::vector<std::unique_ptr<FrameSlot>> slots;
  std::unique_ptr<FrameGate> gate;
  std::atomic<bool> stop_requested{false};
  std::atomic<uint64_t> frames_in{0};
  uint64_t frames_processed = 0;
  uint64_t frames_failed = 0;
  int64_t first_capture_ns = 0;
  int64_t last_estimate_ns = 0;
  std::atomic<double> current_fps{0.0};
  int64_t window_start_ns = 0;
  uint64_t window_in = 0;
  uint64_t window_out = 0;
  uint64_t window_dropped = 0;
  double last_ess = 0.0;
  pf::TrackStatus last_status = pf::TrackStatus::kSearching;
  uint64_t last_seq = 0;
  std::array<double, model::kJointCount> last_spread{};

  // TBB: the thread limit, the arena the graph runs in, and the graph.
  int threads = 1;
  std::unique_ptr<tbb::global_control> thread_limit;
  std::unique_ptr<tbb::task_arena> arena;
  std::unique_ptr<flow::graph> graph;
  std::unique_ptr<flow::sequencer_node<Slot>> entry;
  std::vector<std::unique_ptr<flow::graph_node>> nodes;
};

Tracker::Impl::Impl(const TrackerConfig& cfg, std::unique_ptr<drivers::StereoSource> src,
                    const TrackerOptions& opts, const std::vector<drivers::TruthRow>* truth_rows)
    : config(cfg),
      options(opts),
      source(std::move(src)),
      truth(truth_rows),
      body(cfg.body),
      rig(source->calibration(), cv::Size(cfg.run.processing_width, cfg.run.processing_height)),
      projector(body, rig, cfg.projector),
      stages(cfg, body, rig, projector, opts.config_dir),
      proposal_stage(body, config),
      monitor(cfg.monitor),
      refiner(body, cfg.refine),
      appearance(body, projector, rig, stages.colour(), stages.skin_model(), cfg.cues.skin_adapt,
                 cfg.run.max_in_flight),
      profiler(options.trace_file.empty() ? 0 : cfg.run.trace_max_frames) {
  filter = pf::make_filter(cfg.filter, pf::body_space(cfg.filter, body.limits()));
  particles = std::make_unique<pf::ParticleSet>(model::kStateDim, filter->particles());

  // The prior: a person standing facing the rig; proposals put the same posture under a head.
  const model::State neutral = body.neutral_state(cfg.init.prior_distance_m);
  model::State spread = model::State::Constant(cfg.init.prior_angle_spread_rad);
  for (int i = 0; i < 3; ++i) spread[i] = cfg.init.prior_position_spread_m[i];
  prior = pf::Proposal::from_state(neutral, spread);

  pose_file = std::make_unique<PoseFileWriter>(options.out_dir / "poses.jsonl");
  // The trace is written after the run; a path that cannot take it must fail before.
  if (!options.trace_file.empty()) check_writable(options.trace_file, "--trace file");
  if (!options.publish_url.empty()) publisher = std::make_unique<UdpPublisher>(options.publish_url);
  if (!options.overlay.empty())
    overlay = std::make_unique<OverlayWriter>(options.overlay, projector, 30.0);
  if (!options.http_address.empty()) {
    live_view = std::make_unique<LiveView>(LiveViewAddress::parse(options.http_address));
    view_painter = std::make_unique<OverlayPainter>(projector);
  }

  if (options.pan_tilt != nullptr) {
    const std::optional<model::PtuMount>& mount = source->calibration().ptu;
    if (!mount) {
      spdlog::warn("gaze: the rig has no ptu mount calibration; the head will not be steered");
    } else {
      gaze = std::make_unique<GazeController>(cfg.gaze, *mount, options.pan_tilt->limits());
    }
  }

  const GatePolicy policy =
      cfg.run.mode == RunMode::kRealtime ? GatePolicy::kLatestWins : GatePolicy::kBlock;
  const int slot_count = FrameGate::slots_needed(policy, cfg.run.max_in_flight);
  gate = std::make_unique<FrameGate>(policy, slot_count, cfg.run.max_in_flight);
  const cv::Size size(cfg.run.processing_width, cfg.run.processing_height);
  for (int i = 0; i < slot_count; ++i) {
    auto slot = std::make_unique<FrameSlot>();
    slot->index = i;
    slot->pre.allocate(size);
    slot->error.reserve(256);
    slots.push_back(std::move(slot));
  }

  threads = cfg.run.threads > 0 ? cfg.run.threads : tbb::info::default_concurrency();
  // global_control counts the calling thread; the arena reserves no slot for it, so every
  // one of its `threads` slots is a worker.
  thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                       static_cast<std::size_t>(threads) + 1);
  arena = std::make_unique<tbb::task_arena>(threads, 0);
  // Built inside the arena so that the graph's tasks run there.
  arena->execute([this] { build_graph(); });
}

void Tracker::Impl::build_graph() {
  graph = std::make_unique<flow::graph>();
  flow::graph& g = *graph;
  const auto ordinal_of = [](Slot s) -> std::size_t { return s->ordinal; };
  const auto tag_of = [](Slot s) -> flow::tag_value { return s->ordinal; };
  using Pair = std::tuple<Slot, Slot>;
  using Triple = std::tuple<Slot, Slot, Slot>;
  const auto first_of = [](const auto& t) -> std::size_t { return std::get<0>(t)->ordinal; };

  entry = std::make_unique<flow::sequencer_node<Slot>>(g, ordinal_of);
  auto fan_out = std::make_unique<flow::broadcast_node<Slot>>(g);
  auto pre_l = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    run_stage(*s, kStagePreprocessL, [&] {
      stages.preprocessor().process_metadata(s->raw, s->pre);
      stages.preprocessor().process_camera(0, s->raw, s->pre);
    });
    return s;
  });
  auto pre_r = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    run_stage(*s, kStagePreprocessR,
              [&] { stages.preprocessor().process_camera(1, s->raw, s->pre); });
    return s;
  });
  auto pre_join = std::make_unique<flow::join_node<Pair, flow::tag_matching>>(g, tag_of, tag_of);
  auto pre_order = std::make_unique<flow::sequencer_node<Pair>>(g, first_of);
  auto pre_done = std::make_unique<flow::function_node<Pair, Slot>>(
      g, flow::serial, [](const Pair& p) { return std::get<0>(p); });
  auto cue_ed = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    if (cues::EdgePrepare* edges = stages.edges()) {
      run_stage(*s, kStageEdges, [&] { edges->process(s->pre, s->ed); });
    }
    return s;
  });
  // Cue sd in two halves: the left image's skin, which cue 3d takes over when it would find the
  // same (CueStages::shared_left_skin), then the skin distance image beside cue 3d.
  auto skin_l = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    if (cues::SkinPrepare* skin = stages.skin()) {
      run_stage(*s, kStageSkinLeft, [&] {
        if (appearance.adapts_skin()) skin->set_skin_chroma(appearance.skin_for_frame(s->ordinal));
        skin->find_skin(s->pre, s->sd);
      });
    }
    return s;
  });
  auto cue_sd = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    if (cues::SkinPrepare* skin = stages.skin()) {
      run_stage(*s, kStageSkin, [&] { skin->measure(s->sd); });
    }
    return s;
  });
  auto cue_3d = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
    if (cues::Blobs3DPrepare* blobs3d = stages.blobs3d()) {
      run_stage(*s, kStageBlobs3D, [&] {
        if (appearance.adapts_skin())
          blobs3d->set_skin_chroma(appearance.skin_for_frame(s->ordinal));
        blobs3d->process(s->pre, s->blobs3d, stages.shared_left_skin(s->sd));
      });
      if (stages.person() != nullptr) {
        run_stage(*s, kStagePerson,
                  [&] { stages.process_person(s->pre, s->blobs3d, s->person, s->silhouette); });
      }
    }
    return s;
  });
  auto cue_join =
      std::make_unique<flow::join_node<Triple, flow::tag_matching>>(g, tag_of, tag_of, tag_of);
  auto cue_order = std::make_unique<flow::sequencer_node<Triple>>(g, first_of);
  // The estimation section, from the colour cue to the appearance stage, holds one frame at a
  // time: each frame's colour cue, proposals and filter step start from the previous frame's
  // estimate and learnt appearance. The back edge below opens it for the next frame.
  auto section_gate = std::make_unique<flow::limiter_node<Triple>>(g, 1);
  auto cue_c =
      std::make_unique<flow::function_node<Triple, Slot>>(g, flow::serial, [this](const Triple& t) {
        Slot s = std::get<0>(t);
        if (cues::ColourPrepare* colour = stages.colour()) {
          run_stage(*s, kStageColour, [&] { colour->process(s->pre, s->colour); });
        }
        return s;
      });
  auto propose_node =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        run_stage(*s, kStageProposals, [&] { propose(*s); });
        return s;
      });
  auto filter_node =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        run_stage(*s, kStageFilter, [&] { filter_step(*s); });
        return s;
      });
  // The estimate goes to the sinks and to the appearance stage, which reads the slot beside
  // them; every frame's estimate is in order because the section holds one frame.
  auto filter_done = std::make_unique<flow::broadcast_node<Slot>>(g);
  auto appearance_node =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        run_stage(*s, kStageAppearance, [&] { learn_appearance(*s); });
        return s;
      });
  auto section_done = std::make_unique<flow::function_node<Slot, flow::continue_msg>>(
      g, flow::serial, [](Slot) { return flow::continue_msg(); });
  auto pose_sink =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        run_stage(*s, kStagePoseWriter, [&] { write_pose(*s); });
        return s;
      });
  auto overlay_sink =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        if (overlay) run_stage(*s, kStageOverlay, [&] { draw_overlay(*s); });
        return s;
      });
  auto gaze_sink =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        if (gaze) run_stage(*s, kStageGaze, [&] { steer_gaze(*s); });
        return s;
      });
  auto view_sink =
      std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
        if (live_view) publish_view(*s);
        return s;
      });
  // The optional observer: the estimate against the ground truth, only with truth rows.
  std::unique_ptr<flow::function_node<Slot, Slot>> truth_sink;
  if (truth != nullptr) {
    truth_sink = std::make_unique<flow::function_node<Slot, Slot>>(g, flow::serial, [this](Slot s) {
      run_stage(*s, kStageTruth, [&] { score_truth(*s); });
      return s;
    });
  }
  // A frame is finished, in frame order, once the appearance stage and every sink are done with
  // its slot. The join's arity follows the sinks present.
  const auto join_and_finish = [&]<typename... Nodes>(Nodes&... done) {
    using Tuple = std::tuple<decltype((void)done, Slot{})...>;
    auto join =
        std::make_unique<flow::join_node<Tuple, flow::tag_matching>>(g, ((void)done, tag_of)...);
    auto order = std::make_unique<flow::sequencer_node<Tuple>>(g, first_of);
    auto finish_node = std::make_unique<flow::function_node<Tuple, flow::continue_msg>>(
        g, flow::serial, [this](const Tuple& t) {
          finish(*std::get<0>(t));
          return flow::continue_msg();
        });
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (flow::make_edge(done, flow::input_port<I>(*join)), ...);
    }
    (std::index_sequence_for<Nodes...>{});
    flow::make_edge(*join, *order);
    flow::make_edge(*order, *finish_node);
    nodes.push_back(std::move(join));
    nodes.push_back(std::move(order));
    nodes.push_back(std::move(finish_node));
  };

  // Every edge of the graph.
  flow::make_edge(*entry, *fan_out);
  flow::make_edge(*fan_out, *pre_l);
  flow::make_edge(*fan_out, *pre_r);
  flow::make_edge(*pre_l, flow::input_port<0>(*pre_join));
  flow::make_edge(*pre_r, flow::input_port<1>(*pre_join));
  flow::make_edge(*pre_join, *pre_order);
  flow::make_edge(*pre_order, *pre_done);
  flow::make_edge(*pre_done, *cue_ed);
  flow::make_edge(*pre_done, *skin_l);
  flow::make_edge(*skin_l, *cue_sd);
  flow::make_edge(*skin_l, *cue_3d);
  flow::make_edge(*cue_ed, flow::input_port<0>(*cue_join));
  flow::make_edge(*cue_sd, flow::input_port<1>(*cue_join));
  flow::make_edge(*cue_3d, flow::input_port<2>(*cue_join));
  flow::make_edge(*cue_join, *cue_order);
  flow::make_edge(*cue_order, *section_gate);
  flow::make_edge(*section_gate, *cue_c);
  flow::make_edge(*cue_c, *propose_node);
  flow::make_edge(*propose_node, *filter_node);
  flow::make_edge(*filter_node, *filter_done);
  flow::make_edge(*filter_done, *appearance_node);
  flow::make_edge(*filter_done, *pose_sink);
  flow::make_edge(*filter_done, *overlay_sink);
  flow::make_edge(*filter_done, *gaze_sink);
  flow::make_edge(*filter_done, *view_sink);
  // The one back edge: the learnt appearance is in place, the next frame's colour cue may run.
  // (The skin stages of frame o use frame o - run.max_in_flight's skin, which the frame gate
  // admits o only after; appearance_stage.h.)
  flow::make_edge(*appearance_node, *section_done);
  flow::make_edge(*section_done, section_gate->decrementer());
  if (truth_sink) {
    flow::make_edge(*filter_done, *truth_sink);
    join_and_finish(*appearance_node, *pose_sink, *overlay_sink, *gaze_sink, *view_sink,
                    *truth_sink);
  } else {
    join_and_finish(*appearance_node, *pose_sink, *overlay_sink, *gaze_sink, *view_sink);
  }

  nodes.push_back(std::move(fan_out));
  nodes.push_back(std::move(pre_l));
  nodes.push_back(std::move(pre_r));
  nodes.push_back(std::move(pre_join));
  nodes.push_back(std::move(pre_order));
  nodes.push_back(std::move(pre_done));
  nodes.push_back(std::move(cue_ed));
  nodes.push_back(std::move(skin_l));
  nodes.push_back(std::move(cue_sd));
  nodes.push_back(std::move(cue_3d));
  nodes.push_back(std::move(cue_join));
  nodes.push_back(std::move(cue_order));
  nodes.push_back(std::move(section_gate));
  nodes.push_back(std::move(cue_c));
  nodes.push_back(std::move(propose_node));
  nodes.push_back(std::move(filter_node));
  nodes.push_back(std::move(filter_done));
  nodes.push_back(std::move(appearance_node));
  nodes.push_back(std::move(section_done));
  nodes.push_back(std::move(pose_sink));
  nodes.push_back(std::move(overlay_sink));
  nodes.push_back(std::move(gaze_sink));
  nodes.push_back(std::move(view_sink));
  if (truth_sink) nodes.push_back(std::move(truth_sink));
}

void Tracker::Impl::propose(FrameSlot& s) {
  cues::CueLikelihood& likelihood = stages.likelihood();
  const pf::TrackStatus status = monitor.status();
  cues::FrameMeasurements measurements =
      stages.measurements(s.pre, s.ed, s.sd, s.blobs3d, &s.colour, &s.silhouette);
  measurements.mode =
      status == pf::TrackStatus::kTracking ? cues::ScoringMode::kTrack : cues::ScoringMode::kSearch;
  likelihood.set_frame(measurements);
  const cues::Detections detections = likelihood.detections();
  ProposalInput in;
  in.status = status;
  in.last = last_state;
  in.detections = &detections;
  in.person = &s.person;
  in.T_W_C = s.pre.T_W_C;
  proposal_stage.process(in, s.proposals);
}

void Tracker::Impl::filter_step(FrameSlot& s) {
  if (!filter_initialised) {
    filter->initialize(*particles, prior, s.raw.seq);
    filter_initialised = true;
  }
  pf::StepContext context;
  context.frame = s.raw.seq;
  context.status = monitor.status();
  context.proposals = s.proposals.heads();
  context.tracking_proposals = s.proposals.tracking_moves();
  const pf::Estimate e = filter->step(*particles, stages.likelihood(), context);
  const pf::TrackStatus status = monitor.update_likelihood(e);
  last_state = e.state();
  spdlog::debug(
      "frame {}: {} mean log-l {:.2f} max {:.2f}, position spread {:.3f} m, ESS {:.0f}, "
      "{} proposals, {} reinitialised, {} tracking proposals, {} faces",
      s.raw.seq, pf::track_status_name(status), e.mean_log_likelihood, e.max_log_likelihood,
      e.position_spread, e.ess, s.proposals.head_count, e.reinitialised, s.proposals.tracking_count,
      s.blobs3d.faces.count);

  PoseRecord& r = s.pose;
  r.seq = s.raw.seq;
  r.t_device_ns = s.raw.t_left_ns;
  r.t_capture_ns = s.raw.t_capture_ns;
  r.status = status;
  r.state = e.state();
  s.filter_state = r.state;
  pf::joint_estimate(*particles, filter->estimate_weights(), body, r.joints, r.spread);
  // A track whose upper body is on no person region for several frames follows something else.
  const Eigen::Isometry3d T_C_W = s.pre.T_W_C.inverse();
  int on_candidate = -1;
  const PersonVerdict verdict = monitor.judge(s.person, r.joints, T_C_W, &on_candidate);
  spdlog::debug("frame {}: {} person region(s), best score {:.2f}; the estimate is {}", s.raw.seq,
                s.person.candidates.size(),
                s.person.candidates.empty() ? 0.0 : s.person.candidates.front().score,
                verdict == PersonVerdict::kOnPerson    ? "on a person"
                : verdict == PersonVerdict::kOffPerson ? "off every person"
                                                       : "not judged");
  if (monitor.update_person(verdict)) {
    r.status = monitor.status();
    spdlog::info("frame {}: the estimate has been off every person region for {} frames: lost",
                 s.raw.seq, config.monitor.off_person_frames);
  }
  // Refined against the region it stands on, searching or tracking: off every person there is
  // nothing to fit.
  if (config.refine.enabled && verdict == PersonVerdict::kOnPerson) {
    refine_estimate(s, on_candidate, T_C_W);
  }
  r.ess = e.ess;
  r.pan_rad = s.raw.pan_rad;
  r.tilt_rad = s.raw.tilt_rad;
  if (options.filter_hook) options.filter_hook(r.seq);
  r.t_estimate_ns = monotonic_now_ns();
}

void Tracker::Impl::refine_estimate(FrameSlot& s, int candidate, const Eigen::Isometry3d& T_C_W) {
  PoseRecord& r = s.pose;
  RefineInput in;
  in.person = &s.person;
  in.candidate = candidate;
  in.state = r.state;
  in.T_C_W = T_C_W;
  refiner.refine(in, refined);
  spdlog::debug(
      "frame {}: refined, {} of {} region points on the body, cost {:.1f} -> {:.1f}, pelvis "
      "moved {:.3f} m",
      s.raw.seq, refined.points, refined.region_points, refined.cost_before, refined.cost_after,
      (refined.state.head<3>() - r.state.head<3>()).norm());
  if (!refined.refined) return;
  // The joints stay the particles' mean, moved by what the refinement moved them.
  const model::Pose before = body.pose(r.state);
  const model::Pose after = body.pose(refined.state);
  for (int j = 0; j < model::kJointCount; ++j) {
    r.joints[static_cast<std::size_t>(j)] +=
        after.joints[static_cast<std::size_t>(j)] - before.joints[static_cast<std::size_t>(j)];
  }
  r.state = refined.state;
}

void Tracker::Impl::learn_appearance(FrameSlot& s) {
  AppearanceInput in;
  in.ordinal = s.ordinal;
  in.status = s.pose.status;
  in.state = s.filter_state;
  in.pre = &s.pre;
  in.blobs3d = &s.blobs3d;
  in.colour = &s.colour;
  appearance.process(in, s.appearance);
}

void Tracker::Impl::write_pose(FrameSlot& s) {
  format_pose_json(s.pose, pose_json);
  pose_file->write(pose_json);
  if (publisher) publisher->send(pose_json);
}

void Tracker::Impl::draw_overlay(FrameSlot& s) {
  body.pose(s.pose.state, s.body_pose);
  overlay->write(s.pose.seq, s.pre.left, s.body_pose, s.pre.T_W_C, s.pose.status,
                 current_fps.load(std::memory_order_relaxed));
}

void Tracker::Impl::steer_gaze(FrameSlot& s) {
  GazeInput in;
  in.t_ns = s.raw.t_capture_ns;
  in.status = s.pose.status;
  in.head_W = s.pose.joints[model::kHeadJoint];
  in.pan_rad = s.raw.pan_rad;
  in.tilt_rad = s.raw.tilt_rad;
  if (const std::optional<GazeCommand> cmd = gaze->update(in)) {
    // Speeds first, so the move runs at them (gaze_controller.h).
    options.pan_tilt->command(
        drivers::PanTiltCommand::speed(cmd->pan_speed_rad_s, cmd->tilt_speed_rad_s));
    options.pan_tilt->move_to(cmd->pan_rad, cmd->tilt_rad);
    gaze_commands.fetch_add(1, std::memory_order_relaxed);
  }
}

void Tracker::Impl::publish_view(FrameSlot& s) {
  // The view is a side output: its failures are logged, never fail the frame.
  try {
    LiveStatus status;
    {
      std::lock_guard<std::mutex> lock(view_status_mutex);
      status = view_status;
    }
    const bool ok = !s.failed.load(std::memory_order_acquire);
    if (ok) {
      status.seq = s.pose.seq;
      status.status = s.pose.status;
      status.ess = s.pose.ess;
      status.spread_m = s.pose.spread;
    }
    const cv::Mat* frame = nullptr;
    // Drawn only while someone watches; the copy into the view's slot is the only other cost.
    if (ok && live_view->wants_frames()) {
      body.pose(s.pose.state, view_pose);
      frame = &view_painter->draw(s.pose.seq, s.pre.left, view_pose, s.pre.T_W_C, s.pose.status,
                                  current_fps.load(std::memory_order_relaxed));
    }
    live_view->push(status, frame);
  } catch (const std::exception& e) {
    if (view_errors++ == 0) spdlog::warn("live view: frame {} not shown: {}", s.raw.seq, e.what());
  }
}

void Tracker::Impl::score_truth(FrameSlot& s) {
  const std::ptrdiff_t row = drivers::find_truth(*truth, s.raw.seq);
  if (row >= 0) rms.add(s.pose.joints, (*truth)[static_cast<std::size_t>(row)].joints_W);
}

void Tracker::Impl::finish(FrameSlot& s) {
  if (s.failed.load(std::memory_order_acquire)) {
    ++frames_failed;
    spdlog::warn("frame {} skipped: {}", s.raw.seq, s.error);
  } else {
    ++frames_processed;
    profiler.record(s.raw.seq, s.stages, s.raw.t_capture_ns, s.pose.t_estimate_ns);
    if (first_capture_ns == 0) first_capture_ns = s.raw.t_capture_ns;
    if (last_estimate_ns > 0 && s.pose.t_estimate_ns > last_estimate_ns) {
      // Smoothed output rate for the overlay's corner, 1/s.
      const double instant = 1e9 / static_cast<double>(s.pose.t_estimate_ns - last_estimate_ns);
      const double previous = current_fps.load(std::memory_order_relaxed);
      current_fps.store(previous > 0 ? 0.9 * previous + 0.1 * instant : instant,
                        std::memory_order_relaxed);
    }
    last_estimate_ns = s.pose.t_estimate_ns;
    last_ess = s.pose.ess;
    last_status = s.pose.status;
    last_seq = s.pose.seq;
    last_spread = s.pose.spread;
  }
  if (live_view) {
    std::lock_guard<std::mutex> lock(view_status_mutex);
    LiveStatus& v = view_status;
    v.fps = current_fps.load(std::memory_order_relaxed);
    v.latency_p50_ms = profiler.latency().percentile_ms(50);
    v.latency_p95_ms = profiler.latency().percentile_ms(95);
    v.latency_p99_ms = profiler.latency().percentile_ms(99);
    v.frames_in = frames_in.load(std::memory_order_relaxed);
    v.frames_processed = frames_processed;
    v.frames_dropped = gate->stats().dropped;
    v.frames_failed = frames_failed;
  }
  const int64_t now = monotonic_now_ns();
  if (window_start_ns == 0) window_start_ns = now;
  const double window_s = static_cast<double>(now - window_start_ns) * 1e-9;
  if (window_s >= config.run.status_period_s) {
    const uint64_t in = frames_in.load(std::memory_order_relaxed);
    const uint64_t dropped = gate->stats().dropped;
    const uint64_t out = frames_processed + frames_failed;
    const double fps_out = static_cast<double>(out - window_out) / window_s;
    spdlog::info(
        "status: fps in {:.1f} out {:.1f}, dropped {}, latency p50 {:.1f} ms p99 {:.1f} ms, "
        "ESS {:.0f}, {}",
        static_cast<double>(in - window_in) / window_s, fps_out, dropped - window_dropped,
        profiler.window_latency().percentile_ms(50), profiler.window_latency().percentile_ms(99),
        last_ess, pf::track_status_name(last_status));
    profiler.reset_window();
    window_start_ns = now;
    window_in = in;
    window_out = out;
    window_dropped = dropped;
  }
  const std::optional<Admission> next = gate->complete(s.index);
  if (next) submit(*next);
}

void Tracker::Impl::submit(const Admission& admission) {
  FrameSlot& s = *slots[static_cast<std::size_t>(admission.slot)];
  s.ordinal = admission.ordinal;
  entry->try_put(&s);
}

void Tracker::Impl::warn_if_colour_cues_see_grey(const StereoFrame& frame) const {
  using cues::Cue;
  const cues::CueSet& set = stages.cue_set();
  if (frame.left.empty() || frame.left.channels() != 1) return;
  if (!set.has(Cue::kSkin) && !set.has(Cue::kBlobs3D) && !set.has(Cue::kColour)) return;
  spdlog::warn(
      "the input's images are greyscale but cues {} need colour (skin: sd, 3d; colour: c): they "
      "will find no skin and score nothing useful; track with --cues ed or record in colour",
      set.to_string());
}

void Tracker::Impl::capture_loop(std::string& source_error) {
  const uint64_t max_frames = static_cast<uint64_t>(config.run.max_frames);
  while (!stop_requested.load()) {
    const std::optional<int> index = gate->acquire();
    if (!index) break;
    FrameSlot& s = *slots[static_cast<std::size_t>(*index)];
    s.stages.clear();
    for (StageSpan& span : s.stages.spans) span = StageSpan{};
    s.stages.count = kStageCount;
    s.failed.store(false);
    s.error.clear();
    bool got = false;
    {
      // The capture thread is not an arena worker (TBB may still give it a slot index of its
      // own implicit arena), so it is named explicitly.
      SpanScope span(s.stages, kStageSource, kSourceThreadId);
      try {
        got = source->next(s.raw);
      } catch (const std::exception& e) {
        source_error = e.what();
        spdlog::error("source failed: {}", source_error);
      }
    }
    if (!got) {
      gate->release_unused(*index);
      break;
    }
    if (s.raw.t_capture_ns == 0) s.raw.t_capture_ns = monotonic_now_ns();
    const uint64_t count = frames_in.fetch_add(1) + 1;
    if (count == 1) warn_if_colour_cues_see_grey(s.raw);
    if (const std::optional<Admission> a = gate->offer(*index)) submit(*a);
    if (max_frames > 0 && count >= max_frames) break;
  }
  gate->close();
}

Tracker::Tracker(const TrackerConfig& config, std::unique_ptr<drivers::StereoSource> source,
                 const TrackerOptions& options, const std::vector<drivers::TruthRow>* truth) {
  if (!source) throw std::invalid_argument("Tracker: no frame source");
  impl_ = std::make_unique<Impl>(config, std::move(source), options, truth);
}

Tracker::~Tracker() {
  if (impl_ && impl_->arena && impl_->graph) {
    impl_->stop_requested = true;
    impl_->gate->close();
    impl_->gate->wait_idle();
    impl_->arena->execute([this] { impl_->graph->wait_for_all(); });
  }
}

uint64_t Tracker::gaze_commands() const { return impl_->gaze_commands.load(); }

void Tracker::stop() {
  impl_->stop_requested = true;
  impl_->source->stop();
  impl_->gate->close();
}

RunSummary Tracker::run() {
  Impl& m = *impl_;
  std::thread capture([&] { m.capture_loop(source_error_); });
  capture.join();
  m.gate->wait_idle();
  m.arena->execute([&] { m.graph->wait_for_all(); });

  m.pose_file->close();
  if (m.overlay) m.overlay->close();
  if (m.live_view) {
    // The last frame's counters, which its own view stage ran too early to see.
    LiveStatus last;
    {
      std::lock_guard<std::mutex> lock(m.view_status_mutex);
      last = m.view_status;
    }
    if (m.frames_processed > 0) {
      last.seq = m.last_seq;
      last.status = m.last_status;
      last.ess = m.last_ess;
      last.spread_m = m.last_spread;
    }
    m.live_view->push(last, nullptr);
    const LiveViewStats v = m.live_view->stats();
    spdlog::info("live view: {} frames drawn, {} sent to clients, {} dropped", v.frames_pushed,
                 v.frames_sent, v.frames_dropped);
  }
  RunSummary s;
  const GateStats gs = m.gate->stats();
  s.frames_in = m.frames_in.load();
  s.frames_processed = m.frames_processed;
  s.frames_dropped = gs.dropped;
  s.frames_failed = m.frames_failed;
  s.frames_damaged = m.source->stats().frames_damaged;
  s.wall_s = m.last_estimate_ns > m.first_capture_ns
                 ? static_cast<double>(m.last_estimate_ns - m.first_capture_ns) * 1e-9
                 : 0.0;
  s.fps = s.wall_s > 0 ? static_cast<double>(s.frames_processed) / s.wall_s : 0.0;
  s.latency = Percentiles::of(m.profiler.latency());
  fill_stages(m.profiler, s);
  s.filter = std::string(m.filter->name());
  s.particles = m.filter->particles();
  s.cues = m.stages.cue_set().to_string();
  s.threads = m.threads;
  s.seed = m.config.filter.seed;
  s.mode = m.options.mode_name;
  s.input = m.options.input_name;
  s.interrupted = m.stop_requested.load();
  if (m.truth != nullptr && !m.truth->empty()) s.rms = m.rms.report();
  write_summary(s, m.options.out_dir / "summary.json");
  // After the summary, so that a trace that cannot be written loses only itself.
  if (!m.options.trace_file.empty()) {
    m.profiler.write_trace(m.options.trace_file);
    if (m.profiler.trace_overflow() > 0) {
      spdlog::warn("trace: {} frames beyond run.trace_max_frames were not traced",
                   m.profiler.trace_overflow());
    }
  }
  return s;
}

}  // namespace hmc::pipeline
