// silhouette_score's region -> model direction runs four pixels at a time (SSE2 on x86-64);
// checked here bit for bit against the one-pixel formula of silhouette.h, for every count of
// pixels modulo 4, capsules seen end-on (zero image length) and pixels inside capsules.
#include "cues/person/silhouette.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace hmc::cues {
namespace {

struct Projected {
  float au, av, bu, bv, ra, rb;
};

// The region -> model mean as silhouette.h defines it, one pixel and one capsule at a time.
double region_to_model(const std::vector<Projected>& caps, const Silhouette& s, float fx,
                       float trunc) {
  double back = 0.0;
  for (const SilhouetteSample& q : s.samples) {
    float best = 1e9f;
    for (const Projected& c : caps) {
      const float du = c.bu - c.au, dv = c.bv - c.av, len2 = du * du + dv * dv;
      const float t = len2 > 1e-6f
                          ? std::clamp(((q.u - c.au) * du + (q.v - c.av) * dv) / len2, 0.0f, 1.0f)
                          : 0.0f;
      const float eu = c.au + t * du - q.u, ev = c.av + t * dv - q.v;
      best =
          std::min(best, std::max(0.0f, std::sqrt(eu * eu + ev * ev) - (c.ra + t * (c.rb - c.ra))));
    }
    back += std::min(trunc, best * q.z / fx);
  }
  return back / s.samples.size();
}

TEST(SilhouetteScore, FourAtATimeGivesTheBitsOfTheOnePixelFormula) {
  PersonMeasurement person;
  person.fx = person.fy = 300.0;
  person.cx = 160.0;
  person.cy = 120.0;
  // Every pixel on the region and every axis in the image: the model -> region direction is 0,
  // so the score is half the region -> model mean.
  person.best_distance = cv::Mat::zeros(240, 320, CV_32F);
  const float fx = static_cast<float>(person.fx), trunc = 0.3f;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-0.6, 0.6), y(-0.5, 0.5), z(1.5, 3.5), r(0.03, 0.12);
  std::uniform_real_distribution<float> u(0.0f, 319.0f), v(0.0f, 239.0f), depth(1.5f, 3.5f);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    SegmentAxes axes{};
    std::vector<Projected> caps;
    const int active = 1 + trial % model::kSegmentCount;
    for (int k = 0; k < active; ++k) {
      SegmentAxis& a = axes[k];
      a.active = true;
      a.a_C = Eigen::Vector3d(x(rng), y(rng), z(rng));
      // Every fifth segment points at the camera: its axis projects to one pixel.
      a.b_C = k % 5 == 4 ? a.a_C * 1.1 : Eigen::Vector3d(x(rng), y(rng), z(rng));
      a.x_a = r(rng);
      a.x_b = r(rng);
      const float az = static_cast<float>(a.a_C.z()), bz = static_cast<float>(a.b_C.z());
      caps.push_back({fx * static_cast<float>(a.a_C.x()) / az + 160.0f,
                      fx * static_cast<float>(a.a_C.y()) / az + 120.0f,
                      fx * static_cast<float>(a.b_C.x()) / bz + 160.0f,
                      fx * static_cast<float>(a.b_C.y()) / bz + 120.0f,
                      fx * static_cast<float>(a.x_a) / az, fx * static_cast<float>(a.x_b) / bz});
    }
    Silhouette s;
    s.person = &person;
    s.valid = true;
    const int n = 1 + trial % 50;
    for (int i = 0; i < n; ++i) s.samples.push_back({u(rng), v(rng), depth(rng)});
    const std::optional<float> one_way = silhouette_score(axes, s, false, trunc);
    const std::optional<float> both = silhouette_score(axes, s, true, trunc);
    ASSERT_TRUE(one_way && both);
    ASSERT_EQ(*one_way, 0.0f) << "an axis sample off the image";
    const float expected =
        static_cast<float>(0.5 * (*one_way + region_to_model(caps, s, fx, trunc)));
    ASSERT_EQ(*both, expected) << "trial " << trial << ", " << n << " pixels, " << active
                               << " segments";
    checked += *both > 0.0f;
  }
  // Most trials put pixels off the capsules: the comparison is not of zeros.
  EXPECT_GT(checked, 300);
}

}  // namespace
}  // namespace hmc::cues
