// Counts heap allocations around BodyModel::pose and Projector::project: the per-particle
// path must allocate nothing. Global operator new is replaced in this binary only.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "model/projector.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hmc::model {
namespace {

TEST(ProjectorAllocations, PoseAndProjectAllocateNothing) {
  const BodyModel model;
  const StereoRig rig(default_stereo_calibration(), cv::Size(320, 240));
  ProjectorConfig config;
  config.project_right = true;  // both cameras: all the work project() can do
  const Projector projector(model, rig, config);
  auto pose = std::make_unique<Pose>();
  auto view = std::make_unique<ModelView>();
  State x = model.neutral_state(2.0);
  const Eigen::Isometry3d T_W_C = rig.T_W_C(0.1, -0.05);
  const long before = g_allocations.load();
  for (int i = 0; i < 100; ++i) {
    x[kShoulderLFlex] = 0.01 * i;
    model.pose(x, *pose);
    projector.project(*pose, T_W_C, i % 2 ? PartMask::kFullBody : PartMask::kTorsoHead, *view);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(view->cameras[0].contour_count, 0);
}

}  // namespace
}  // namespace hmc::model
