#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <initializer_list>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/blobs3d/face_detector.h"
#include "cues/colour/colour_cue.h"
#include "cues/skin/skin_cue.h"
#include "cues/skin/skin_model.h"
#include "test_scene.h"

namespace hmc::cues {
namespace {

SkinModel shipped_skin() {
  return SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml");
}

/// Draws skin-coloured spheres (radius r, centre p_W) into both rectified images.
void draw_spheres(const testing::Scene& scene, const std::vector<Eigen::Vector3d>& centres_W,
                  const std::vector<double>& radii, PreprocessedFrame& f) {
  f.allocate(scene.rig->processing_size());
  f.T_W_C = scene.T_W_C;
  testing::paint_background(f.left, 5);
  testing::paint_background(f.right, 5);
  const Eigen::Isometry3d T_C_W = scene.T_W_C.inverse();
  for (std::size_t i = 0; i < centres_W.size(); ++i) {
    const Eigen::Vector3d p = T_C_W * centres_W[i];
    const double r_px = scene.rig->fx() * radii[i] / p.z();
    const Eigen::Vector2d l = scene.rig->project_left(p), r = scene.rig->project_right(p);
    // Sub-pixel centres (shift 4) so the drawn disc is where the sphere is.
    const int s = 16;
    cv::circle(f.left, {cvRound(l.x() * s), cvRound(l.y() * s)}, cvRound(r_px * s),
               testing::kSkinBgr, cv::FILLED, cv::LINE_AA, 4);
    cv::circle(f.right, {cvRound(r.x() * s), cvRound(r.y() * s)}, cvRound(r_px * s),
               testing::kSkinBgr, cv::FILLED, cv::LINE_AA, 4);
  }
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
}

TEST(Blobs3D, TriangulatesHeadAndHandsAtTwoMetres) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  Blobs3DPrepare prepare(skin, *scene.rig);
  const std::vector<Eigen::Vector3d> truth{
      {0.02, -0.45, 2.0}, {-0.38, -0.05, 1.9}, {0.33, 0.05, 2.1}};
  PreprocessedFrame f;
  draw_spheres(scene, truth, {0.09, 0.05, 0.05}, f);
  Blobs3DMeasurement m;
  prepare.process(f, m);
  ASSERT_TRUE(m.valid);
  ASSERT_EQ(m.point_count, 3);
  for (const Eigen::Vector3d& t : truth) {
    double best = 1e9;
    for (int i = 0; i < m.point_count; ++i) best = std::min(best, (m.points[i].p_W - t).norm());
    EXPECT_LT(best, 0.04) << "no triangulated blob within 4 cm of " << t.transpose();
  }
  ASSERT_GE(m.head, 0);
  EXPECT_LT((m.head_W - truth[0]).norm(), 0.04) << "the largest blob is the head";
  EXPECT_EQ(m.hand_count(), 2);

  // Scoring: a model at the truth beats one with a hand 20 cm off; left/right swaps are free.
  model::ModelView view;
  view.mask = model::PartMask::kFullBody;
  view.head_W = truth[0];
  view.hand_l_W = truth[2];
  view.hand_r_W = truth[1];
  const std::optional<float> at_truth = blobs3d_score(view, m);
  ASSERT_TRUE(at_truth.has_value());
  EXPECT_LT(*at_truth, 0.03f);
  view.hand_l_W.x() += 0.2;
  EXPECT_GT(*blobs3d_score(view, m), *at_truth + 0.05f);
}

// A skin-coloured object larger than the face (furniture, a photograph) becomes the labelled
// head; the true head is still a head candidate, proposals can start there, and with
// head_nearest_candidate a model head on it scores as well as one on the labelled blob.
// Cue 3d given cue sd's left skin (same model and blob settings) measures exactly what it
// measures finding that skin itself, and only the right image's skin is its own.
TEST(Blobs3D, TakingOverCueSdsLeftSkinChangesNothing) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const std::vector<Eigen::Vector3d> truth{
      {0.02, -0.45, 2.0}, {-0.38, -0.05, 1.9}, {0.33, 0.05, 2.1}};
  PreprocessedFrame f;
  draw_spheres(scene, truth, {0.09, 0.05, 0.05}, f);
  SkinPrepare sd(skin);
  SkinMeasurement left;
  sd.find_skin(f, left);
  ASSERT_EQ(left.blobs.count, 3);

  Blobs3DPrepare own(skin, *scene.rig);
  Blobs3DPrepare taking_over(skin, *scene.rig);
  Blobs3DMeasurement a, b;
  own.process(f, a);
  taking_over.process(f, b, &left);
  ASSERT_TRUE(a.valid && b.valid);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(cv::norm(a.probability[k], b.probability[k], cv::NORM_INF), 0.0) << k;
    EXPECT_EQ(cv::norm(a.mask[k], b.mask[k], cv::NORM_INF), 0.0) << k;
    ASSERT_EQ(a.blobs[k].count, b.blobs[k].count) << k;
    for (int i = 0; i < a.blobs[k].count; ++i) {
      EXPECT_EQ(a.blobs[k].blobs[i].centroid, b.blobs[k].blobs[i].centroid);
    }
  }
  ASSERT_EQ(a.point_count, 3);
  ASSERT_EQ(a.point_count, b.point_count);
  for (int i = 0; i < a.point_count; ++i) EXPECT_EQ(a.points[i].p_W, b.points[i].p_W);
  EXPECT_EQ(a.head, b.head);

  // The left skin really is taken over: a left skin with no blob leaves cue 3d none to match.
  SkinMeasurement empty = left;
  empty.blobs.count = 0;
  empty.mask.setTo(0);
  Blobs3DMeasurement c;
  taking_over.process(f, c, &empty);
  EXPECT_EQ(c.blobs[0].count, 0);
  EXPECT_EQ(c.point_count, 0);
}

TEST(Blobs3D, HeadIsScoredAgainstTheNearestHeadSizedBlob) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(0.02, -0.45, 2.0), clutter(-0.6, -0.3, 2.4);
  PreprocessedFrame f;
  draw_spheres(scene, {head, clutter}, {0.09, 0.14}, f);
  for (const bool nearest : {true, false}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.head_nearest_candidate = nearest;
    c.head_area_m2 = 0.0;  // largest first, so the clutter is the labelled head
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 2);
    ASSERT_GE(m.head, 0);
    EXPECT_LT((m.head_W - clutter).norm(), 0.05) << "the larger blob is labelled head";
    ASSERT_EQ(m.head_candidate_count, 2);
    EXPECT_LT((m.head_candidates_W[1] - head).norm(), 0.04);
    EXPECT_EQ(m.head_scored_candidates, nearest ? 2 : 1);
    model::ModelView view;
    view.mask = model::PartMask::kTorsoHead;
    view.head_W = head;
    const std::optional<float> d = blobs3d_score(view, m);
    ASSERT_TRUE(d.has_value());
    if (nearest) {
      EXPECT_LT(*d, 0.04f);
    } else {
      // The head term only sees the clutter, 70 cm away: truncated at truncate_m.
      EXPECT_FLOAT_EQ(*d, static_cast<float>(c.truncate_m));
    }
  }
}

// Ranked by closeness to a face's skin area, a face-sized blob outranks a larger skin-coloured
// patch of the wall behind (whose metric area grows with depth^2) as the labelled head.
TEST(Blobs3D, FaceSizedBlobOutranksALargerFarPatch) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(0.02, -0.45, 2.0), wall(0.8, -0.4, 4.0);
  PreprocessedFrame f;
  draw_spheres(scene, {head, wall}, {0.1, 0.12}, f);
  for (const double head_area : {0.035, 0.0}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.head_area_m2 = head_area;
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 2);
    ASSERT_GE(m.head, 0);
    ASSERT_EQ(m.head_candidate_count, 2);
    // 1 px of disparity is ~0.5 m of depth at 4 m, so the wall is only checked to 30 cm.
    const bool by_size = head_area > 0.0;
    EXPECT_LT((m.head_W - (by_size ? head : wall)).norm(), by_size ? 0.08 : 0.3) << head_area;
    EXPECT_LT((m.head_candidates_W[1] - (by_size ? wall : head)).norm(), by_size ? 0.3 : 0.08);
  }
}

// Two skin-coloured objects larger than the hands take the "two largest remaining blobs";
// with hand_nearest_candidate each model hand is scored against the nearest plausible blob
// other than the head's, so a model with its hands on the real hands scores near zero.
TEST(Blobs3D, HandsAreScoredAgainstTheNearestBlobOtherThanTheHead) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(0.02, -0.45, 2.0), hand_l(0.35, 0.0, 2.0), hand_r(-0.35, 0.0, 2.0);
  const Eigen::Vector3d clutter_a(-0.9, 0.3, 2.3), clutter_b(0.9, 0.3, 2.3);
  PreprocessedFrame f;
  draw_spheres(scene, {head, hand_l, hand_r, clutter_a, clutter_b}, {0.1, 0.05, 0.05, 0.09, 0.09},
               f);
  model::ModelView view;
  view.mask = model::PartMask::kFullBody;
  view.head_W = head;
  view.hand_l_W = hand_l;
  view.hand_r_W = hand_r;
  for (const bool nearest : {true, false}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.hand_nearest_candidate = nearest;
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 5);
    EXPECT_EQ(m.hand_candidate_count, nearest ? 5 : 0);
    const std::optional<float> d = blobs3d_score(view, m);
    ASSERT_TRUE(d.has_value());
    if (nearest) {
      EXPECT_LT(*d, 0.04f);
      // Both model hands on the face do not score: the head's blob is not a hand candidate.
      model::ModelView on_face = view;
      on_face.hand_l_W = on_face.hand_r_W = head;
      EXPECT_GT(*blobs3d_score(on_face, m), *d + 0.1f);
    } else {
      EXPECT_GT(*d, 0.2f) << "the hand terms see the larger clutter blobs";
    }
  }
}

/// A skin patch on the right of the sphere (centre_W, radius_m), touching it, in the right image
/// only, `width` sphere radii wide: the blob is cut differently in the two images.
void cut_in_right_image(const testing::Scene& scene, const Eigen::Vector3d& centre_W,
                        double radius_m, double width, PreprocessedFrame& f) {
  const Eigen::Vector3d c = scene.T_W_C.inverse() * centre_W;
  const Eigen::Vector2d r = scene.rig->project_right(c);
  const double r_px = scene.rig->fx() * radius_m / c.z();
  cv::rectangle(f.right,
                cv::Rect(cvRound(r.x() + 0.6 * r_px), cvRound(r.y() - 0.4 * r_px),
                         cvRound(width * r_px), cvRound(0.8 * r_px)),
                testing::kSkinBgr, cv::FILLED);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
}

// A blob cut differently in the two images (here a skin-coloured collar joins the face in the
// right image only) moves the right centroid; the intensity-refined disparity keeps the depth.
TEST(Blobs3D, RefinedDisparityIgnoresADifferentCutInOneImage) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(0.02, -0.3, 2.4);
  PreprocessedFrame f;
  draw_spheres(scene, {head}, {0.1}, f);
  cut_in_right_image(scene, head, 0.1, 1.2, f);
  for (const double refine : {6.0, 0.0}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.match.refine_disparity_px = refine;
    c.match.check_block_matching = false;  // BlockMatchingCorrectsACutThatFoolsTheCentroids
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 1);
    // Along the viewing ray, the error is almost all depth.
    const double depth_error = (m.points[0].p_W - head).norm();
    if (refine > 0.0) {
      EXPECT_LT(depth_error, 0.08);
    } else {
      EXPECT_GT(depth_error, 0.2) << "the centroids alone should be fooled by the cut";
    }
  }
}

// Dark specks on the spheres' surfaces, the same 3D points in both images, so that block
// matching finds texture on the skin (darker, same chromaticity: still skin).
void speckle_spheres(const testing::Scene& scene, const std::vector<Eigen::Vector3d>& centres_W,
                     const std::vector<double>& radii, PreprocessedFrame& f) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Isometry3d T_C_W = scene.T_W_C.inverse();
  for (std::size_t i = 0; i < centres_W.size(); ++i) {
    const Eigen::Vector3d c = T_C_W * centres_W[i];
    for (int k = 0; k < 400; ++k) {
      Eigen::Vector3d d(n(rng), n(rng), -std::abs(n(rng)));  // the half facing the camera
      const Eigen::Vector3d p = c + radii[i] * d.normalized();
      const Eigen::Vector2d l = scene.rig->project_left(p), r = scene.rig->project_right(p);
      const cv::Scalar dark = 0.6 * testing::kSkinBgr;
      cv::circle(f.left, {cvRound(l.x()), cvRound(l.y())}, 0, dark, cv::FILLED);
      cv::circle(f.right, {cvRound(r.x()), cvRound(r.y())}, 0, dark, cv::FILLED);
    }
  }
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
}

// A wider cut than above, with no disparity refinement: the centroids are 8 px off, and the
// block-matching map, where the skin has texture, puts the blob back at its depth.
TEST(Blobs3D, BlockMatchingCorrectsACutThatFoolsTheCentroids) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(0.02, -0.3, 2.4);
  PreprocessedFrame f;
  draw_spheres(scene, {head}, {0.1}, f);
  speckle_spheres(scene, {head}, {0.1}, f);
  cut_in_right_image(scene, head, 0.1, 2.5, f);
  for (const bool check : {true, false}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.match.refine_disparity_px = 0.0;
    c.match.check_block_matching = check;
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 1);
    const double depth_error = (m.points[0].p_W - head).norm();
    if (check) {
      EXPECT_LT(depth_error, 0.08);
    } else {
      EXPECT_GT(depth_error, 0.5) << "the centroids alone should be fooled by the cut";
    }
  }
}

// A bare forearm and its hand make one long skin blob whose centroid is mid-forearm; with
// hand_at_blob_ends the hand is looked for at the blob's ends, and a model hand on the palm
// scores as well as on a round hand blob.
TEST(Blobs3D, LongBlobPutsTheHandAtItsEnd) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d head(-0.15, -0.5, 2.0);
  const Eigen::Vector3d elbow(0.1, 0.1, 2.0);
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -0.5, 0.0).normalized();
  const Eigen::Vector3d tip = elbow + 0.43 * dir;  // forearm 25 cm + hand 18 cm
  const Eigen::Vector3d palm = tip - 0.108 * dir;  // 40% of the hand from the wrist
  PreprocessedFrame f;
  draw_spheres(scene, {head}, {0.12}, f);
  const Eigen::Isometry3d T_C_W = scene.T_W_C.inverse();
  const double thick_px = scene.rig->fx() * 0.06 / 2.0;
  for (int k = 0; k < 2; ++k) {
    const auto px = [&](const Eigen::Vector3d& p_W) {
      const Eigen::Vector2d uv =
          k == 0 ? scene.rig->project_left(T_C_W * p_W) : scene.rig->project_right(T_C_W * p_W);
      return cv::Point(cvRound(uv.x()), cvRound(uv.y()));
    };
    cv::line(k == 0 ? f.left : f.right, px(elbow), px(tip), testing::kSkinBgr, cvRound(thick_px));
  }
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
  std::array<float, 2> scores{};
  for (const bool ends : {true, false}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.head_area_m2 = 0.0;  // the head is the largest blob: the arm is as large as a face
    c.hand_at_blob_ends = ends;
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 2);
    ASSERT_GE(m.head, 0);
    EXPECT_LT((m.head_W - head).norm(), 0.05);
    const Blob3D& arm = m.points[1 - m.head];
    // The bar has no texture, so its depth is a few cm off; compare in the image, and score a
    // model hand on the palm's ray at the blob's depth.
    const auto image_gap = [&](const Eigen::Vector3d& a_W) {
      return (scene.rig->project_left(T_C_W * a_W) - scene.rig->project_left(T_C_W * palm)).norm();
    };
    const double centroid_gap = image_gap(arm.p_W);
    EXPECT_GT(centroid_gap, scene.rig->fx() * 0.08 / 2.0) << "the centroid sits mid-forearm";
    double nearest = 1e9;
    for (int e = 0; e < arm.hand_point_count(); ++e) {
      nearest = std::min(nearest, image_gap(arm.hand_point(e)));
    }
    const Eigen::Vector3d palm_at_blob_depth =
        scene.T_W_C * ((T_C_W * palm) * ((T_C_W * arm.p_W).z() / (T_C_W * palm).z()));
    model::ModelView view;
    view.mask = model::PartMask::kFullBody;
    view.head_W = head;
    view.hand_l_W = palm_at_blob_depth;
    view.hand_r_W = palm + Eigen::Vector3d(-0.9, 0.0, 0.0);  // a hand with no blob
    scores[ends ? 0 : 1] = *blobs3d_score(view, m);
    if (ends) {
      ASSERT_TRUE(arm.has_ends);
      EXPECT_LT(nearest, 0.6 * centroid_gap) << nearest << " px vs " << centroid_gap << " px";
    } else {
      EXPECT_FALSE(arm.has_ends);
    }
  }
  // The model hand on the palm: a few cm from an end, against about 10 cm from the centroid.
  EXPECT_LT(scores[0], scores[1] - 0.015f) << scores[0] << " vs " << scores[1];
  // A round hand-sized blob keeps its centroid.
  PreprocessedFrame g;
  draw_spheres(scene, {head, palm}, {0.12, 0.045}, g);
  Blobs3DConfig c;
  c.use_face_detector = false;
  c.head_area_m2 = 0.0;
  Blobs3DPrepare prepare(skin, *scene.rig, c);
  Blobs3DMeasurement m;
  prepare.process(g, m);
  ASSERT_EQ(m.point_count, 2);
  EXPECT_FALSE(m.points[1 - m.head].has_ends);
}

// A scored measurement with blob 0 as the head and the hand blobs after it, each a hand
// candidate, the first two labelled as the hands.
Blobs3DMeasurement head_and_hand_blobs(const Eigen::Vector3d& head,
                                       std::initializer_list<Eigen::Vector3d> hands) {
  Blobs3DMeasurement m;
  m.points[0].p_W = head;
  m.point_count = 1;
  m.head = 0;
  m.head_W = head;
  m.head_candidates_W[0] = head;
  m.head_candidate_points[0] = 0;
  m.head_candidate_count = m.head_scored_candidates = 1;
  m.hands = {-1, -1};
  for (const Eigen::Vector3d& hand : hands) {
    const int k = m.point_count++;
    m.points[k].p_W = hand;
    if (k <= 2) m.hands[k - 1] = k;
    m.hand_candidates[m.hand_candidate_count++] = k;
  }
  m.valid = true;
  return m;
}

// A face turned away or a palm the torso hides (model::CameraView) costs hidden_part_m and takes
// no blob.
TEST(Blobs3D, HiddenPartsCostAConstantAndExplainNothing) {
  const std::array<Eigen::Vector3d, 2> blobs{Eigen::Vector3d(0.0, -0.45, 2.0),
                                             Eigen::Vector3d(0.3, 0.0, 2.0)};
  Blobs3DMeasurement m = head_and_hand_blobs(blobs[0], {blobs[1]});
  model::ModelView view;
  view.mask = model::PartMask::kFullBody;
  view.head_W = blobs[0];
  view.hand_l_W = blobs[1];
  view.hand_r_W = blobs[1] + Eigen::Vector3d(0.0, 0.2, 0.0);
  EXPECT_NEAR(*blobs3d_score(view, m), 0.2f / 3.0f, 1e-6);
  view.cameras[0].hand_r_visible = false;
  EXPECT_NEAR(*blobs3d_score(view, m), m.hidden_part_m / 3.0f, 1e-6);
  view.cameras[0].face_visible = false;
  EXPECT_NEAR(*blobs3d_score(view, m), 2.0f * m.hidden_part_m / 3.0f, 1e-6);
  // With explain_blobs the hand blob is explained by the visible left hand; hide that one too
  // and nothing explains it: the truncation.
  view.cameras[0].face_visible = true;
  EXPECT_NEAR(*blobs3d_score(view, m, true), m.hidden_part_m / 4.0f, 1e-6);
  view.cameras[0].hand_l_visible = false;
  EXPECT_NEAR(*blobs3d_score(view, m, true), (2.0f * m.hidden_part_m + m.truncate_m) / 4.0f, 1e-6);
}

TEST(Blobs3D, AbsentWithoutBlobsAndRejectsWrongSize) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  Blobs3DPrepare prepare(skin, *scene.rig);
  PreprocessedFrame f;
  draw_spheres(scene, {}, {}, f);
  Blobs3DMeasurement m;
  prepare.process(f, m);
  EXPECT_EQ(m.point_count, 0);
  EXPECT_FALSE(m.available(model::PartMask::kFullBody));
  model::ModelView view;
  EXPECT_FALSE(blobs3d_score(view, m).has_value());
  PreprocessedFrame big;
  big.allocate(cv::Size(640, 480));
  EXPECT_THROW(prepare.process(big, m), std::invalid_argument);
  PreprocessedFrame empty;
  EXPECT_THROW(prepare.process(empty, m), std::invalid_argument);
}

// Both model hands on the left hand's blob score as well as one on each hand, until the blob
// that no model hand reaches (a raised right hand) is scored too.
TEST(Blobs3D, ExplainBlobsPenalisesABlobNoModelHandReaches) {
  const std::array<Eigen::Vector3d, 3> blobs{Eigen::Vector3d(0.0, -0.45, 2.0),
                                             Eigen::Vector3d(0.3, 0.0, 2.0),
                                             Eigen::Vector3d(-0.3, -0.6, 2.0)};
  const Blobs3DMeasurement m = head_and_hand_blobs(blobs[0], {blobs[1], blobs[2]});
  model::ModelView both_on_one;
  both_on_one.mask = model::PartMask::kFullBody;
  both_on_one.head_W = blobs[0];
  both_on_one.hand_l_W = both_on_one.hand_r_W = blobs[1];
  model::ModelView one_each = both_on_one;
  one_each.hand_r_W = blobs[2];
  EXPECT_FLOAT_EQ(*blobs3d_score(both_on_one, m), *blobs3d_score(one_each, m));
  EXPECT_FLOAT_EQ(*blobs3d_score(one_each, m, true), 0.0f);
  // The raised hand is 0.85 m from the other blob: the truncation, 0.5 m, over 5 terms.
  EXPECT_NEAR(*blobs3d_score(both_on_one, m, true), 0.5f / 5.0f, 1e-6);
}

// A hand the scene hides leaves one hand blob: with exclusive_hands the two model hands on
// that blob cost more than one on it and the other where no blob is, and a long blob's two
// ends are two hand points, so two hands together on one long blob cost nothing extra.
TEST(Blobs3D, ExclusiveHandsKeepTwoModelHandsOffOneHandPoint) {
  const Eigen::Vector3d head(0.0, -0.45, 2.0), raised(-0.3, -0.6, 2.0);
  Blobs3DMeasurement m = head_and_hand_blobs(head, {raised});
  model::ModelView both_on_one;
  both_on_one.mask = model::PartMask::kFullBody;
  both_on_one.head_W = head;
  both_on_one.hand_l_W = both_on_one.hand_r_W = raised;
  model::ModelView one_hanging = both_on_one;
  one_hanging.hand_l_W = Eigen::Vector3d(0.25, 0.45, 2.0);  // 1.2 m from the blob
  // Without exclusivity the shared blob is free: the hanging hand pays the truncation.
  EXPECT_FLOAT_EQ(*blobs3d_score(both_on_one, m), 0.0f);
  EXPECT_NEAR(*blobs3d_score(one_hanging, m), m.truncate_m / 3.0f, 1e-6);
  // With it, one of the two hands on the blob takes its next point (none: the truncation).
  EXPECT_NEAR(*blobs3d_score(both_on_one, m, false, true), m.truncate_m / 3.0f, 1e-6);
  EXPECT_NEAR(*blobs3d_score(one_hanging, m, false, true), m.truncate_m / 3.0f, 1e-6);
  // The cheaper assignment wins: a hand slightly off the shared point keeps it when the other
  // hand sits exactly on it and has a second point 0.1 m away.
  m.points[2].p_W = raised + Eigen::Vector3d(0.1, 0.0, 0.0);
  m.point_count = 3;
  m.hand_candidates[1] = 2;
  m.hand_candidate_count = 2;
  model::ModelView near_pair = both_on_one;
  near_pair.hand_l_W = raised + Eigen::Vector3d(0.0, 0.05, 0.0);
  // l: 0.05 to blob 1, ~0.112 to blob 2; r: 0 to blob 1, 0.1 to blob 2.
  const float expected = std::min(0.05f + 0.1f, std::hypot(0.1f, 0.05f) + 0.0f) / 3.0f;
  EXPECT_NEAR(*blobs3d_score(near_pair, m, false, true), expected, 1e-6);
  // A hidden model hand takes no point, so the other keeps the blob at no cost.
  near_pair.cameras[0].hand_l_visible = false;
  EXPECT_NEAR(*blobs3d_score(near_pair, m, false, true), m.hidden_part_m / 3.0f, 1e-6);
  // Two hands together in one long blob: one on each end costs nothing.
  Blob3D& joined = m.points[1];
  joined.has_ends = true;
  joined.ends_W = {raised, raised + Eigen::Vector3d(0.2, 0.0, 0.0)};
  m.hand_candidate_count = 1;
  model::ModelView on_the_ends = both_on_one;
  on_the_ends.hand_r_W = joined.ends_W[1];
  EXPECT_FLOAT_EQ(*blobs3d_score(on_the_ends, m, false, true), 0.0f);
}

// A raised bare forearm makes one long blob, hand at the top end and elbow at the bottom: a
// model palm at either end explains it, and so do two hands together, one on each end; a palm
// away from both ends does not.
TEST(Blobs3D, ALongBlobIsExplainedByAPalmAtEitherEnd) {
  const Eigen::Vector3d head(0.0, -0.45, 2.0), hand_l(0.3, 0.0, 2.0);
  const Eigen::Vector3d top(-0.3, -0.7, 2.0), bottom(-0.3, -0.45, 2.0);
  Blobs3DMeasurement m = head_and_hand_blobs(head, {0.5 * (top + bottom), hand_l});
  Blob3D& forearm = m.points[1];
  forearm.has_ends = true;
  forearm.ends_W = {top, bottom};
  model::ModelView reaching;
  reaching.mask = model::PartMask::kFullBody;
  reaching.head_W = head;
  reaching.hand_l_W = hand_l;
  reaching.elbow_l_W = hand_l + Eigen::Vector3d(0.0, -0.25, 0.0);
  reaching.shoulder_l_W = Eigen::Vector3d(0.2, -0.25, 2.0);
  reaching.shoulder_r_W = Eigen::Vector3d(-0.2, -0.2, 2.0);
  reaching.elbow_r_W = Eigen::Vector3d(-0.3, -0.4, 2.0);
  reaching.hand_r_W = top;
  model::ModelView parked = reaching;
  parked.elbow_r_W = Eigen::Vector3d(-0.3, -0.2, 2.0);
  parked.hand_r_W = bottom;
  // Head, two hands and two blobs to explain: five terms.
  EXPECT_FLOAT_EQ(*blobs3d_score(reaching, m, true), 0.0f);
  EXPECT_FLOAT_EQ(*blobs3d_score(parked, m, true), 0.0f);
  model::ModelView away = reaching;
  away.hand_r_W = Eigen::Vector3d(-0.3, -0.1, 2.0);  // 0.35 m below the blob's lower end
  EXPECT_GT(*blobs3d_score(away, m, true), 0.0f);
  model::ModelView together = reaching;
  together.hand_l_W = bottom;
  together.elbow_l_W = Eigen::Vector3d(0.1, -0.3, 2.0);
  m.point_count = 2;
  m.hand_candidate_count = 1;
  EXPECT_FLOAT_EQ(*blobs3d_score(together, m, true, true), 0.0f);
}

// A hand raised in front of or beside the face joins the head's skin blob, and the hand has no
// blob of its own: a model hand at the blob's end away from the model head scores, one at the
// face's end does not.
TEST(Blobs3D, AHandJoiningTheHeadBlobIsAtItsEndAwayFromTheModelHead) {
  const Eigen::Vector3d face(0.0, -0.45, 2.0), raised(0.1, -0.75, 2.0), hand_l(0.3, 0.0, 2.0);
  const Eigen::Vector3d centroid(0.0, -0.5, 2.0);
  Blobs3DMeasurement m = head_and_hand_blobs(centroid, {hand_l});
  Blob3D& joined = m.points[0];
  joined.has_ends = true;
  joined.ends_W = {raised, face};
  joined.metric_area_m2 = 0.075f;
  // Cue 3d lists every plausible blob, the head's too, as a hand candidate.
  m.hand_candidates[m.hand_candidate_count++] = 0;
  m.head_hand_area_m2 = static_cast<float>(Blobs3DConfig{}.head_hand_area_m2);
  ASSERT_TRUE(m.holds_hand(joined));

  model::ModelView up;
  up.mask = model::PartMask::kFullBody;
  up.head_W = face;
  up.hand_l_W = hand_l;
  up.hand_r_W = raised;
  model::ModelView down = up;
  down.hand_r_W = Eigen::Vector3d(-0.3, 0.0, 2.0);
  model::ModelView on_face = up;
  on_face.hand_r_W = face;
  // The head on the blob's face end (5 cm from its centroid), then the two hands: three terms.
  EXPECT_NEAR(*blobs3d_score(up, m), 0.0f, 1e-6);
  EXPECT_NEAR(*blobs3d_score(down, m), 0.5f / 3.0f, 1e-6);
  EXPECT_NEAR(*blobs3d_score(on_face, m), (raised - face).norm() / 3.0f, 1e-6);

  // A face-sized head blob holds no hand: the raised model hand finds only the other blob.
  joined.metric_area_m2 = 0.035f;
  EXPECT_FALSE(m.holds_hand(joined));
  EXPECT_NEAR(*blobs3d_score(up, m), (0.05f + 0.5f) / 3.0f, 1e-6);
  joined.metric_area_m2 = 0.075f;
  m.head_hand_area_m2 = 0.0f;
  EXPECT_FALSE(m.holds_hand(joined)) << "0 turns it off";
}

// A blob truncate_m or more from the model head is not the head's: when the face makes
// no 3D blob (a hand before it in one camera only), the hand left at the waist is the only blob
// and is labelled the head, and a model hand may still take it, so a body on the true face is
// not outscored by one slid down with its head on that hand.
TEST(Blobs3D, ABlobBeyondTheHeadTruncationIsLeftToTheHands) {
  const Eigen::Vector3d face(0.0, -0.3, 2.6), waist_hand(0.2, 0.3, 2.7);
  Blobs3DMeasurement m = head_and_hand_blobs(waist_hand, {});
  m.hand_candidates[m.hand_candidate_count++] = 0;
  const float t = m.truncate_m;
  ASSERT_GT((face - waist_hand).norm(), t);
  model::ModelView view;
  view.mask = model::PartMask::kFullBody;
  view.head_W = face;
  view.hand_l_W = waist_hand;
  view.hand_r_W = Eigen::Vector3d(-0.5, 0.3, 2.3);  // no blob near it
  EXPECT_NEAR(*blobs3d_score(view, m), (t + 0.0f + t) / 3.0f, 1e-6);
  // Within the truncation the head takes the blob, and no model hand may: with no blob left
  // for them, the hands add no terms.
  model::ModelView near = view;
  near.head_W = waist_hand + Eigen::Vector3d(0.0, -0.3, 0.0);
  EXPECT_NEAR(*blobs3d_score(near, m), 0.3f, 1e-6);
}

// A hand raised in front of the face joins it into one skin blob spanning two depths; the
// blob's one disparity would put both its ends between them, so each end of a blob that large
// (head_hand_area_m2) gets its own.
TEST(Blobs3D, AFaceJoinedByANearerHandHasEachEndAtItsOwnDepth) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  const Eigen::Vector3d face(0.0, -0.3, 2.4), hand(0.17, -0.3, 2.0);
  PreprocessedFrame f;
  // The hand is drawn last, in front of the face.
  draw_spheres(scene, {face, hand}, {0.11, 0.09}, f);
  speckle_spheres(scene, {face, hand}, {0.11, 0.09}, f);
  const Eigen::Isometry3d T_C_W = scene.T_W_C.inverse();
  std::array<double, 2> depth_gap{};
  for (const double joined_area : {Blobs3DConfig{}.head_hand_area_m2, 0.0}) {
    Blobs3DConfig c;
    c.use_face_detector = false;
    c.head_hand_area_m2 = joined_area;
    Blobs3DPrepare prepare(skin, *scene.rig, c);
    Blobs3DMeasurement m;
    prepare.process(f, m);
    ASSERT_EQ(m.point_count, 1) << "face and hand should make one blob";
    const Blob3D& blob = m.points[0];
    ASSERT_TRUE(blob.has_ends);
    ASSERT_GT(blob.metric_area_m2, Blobs3DConfig{}.head_hand_area_m2);
    // The end on the right of the image (larger x in W) is the hand's.
    const int hand_end = blob.ends_W[0].x() > blob.ends_W[1].x() ? 0 : 1;
    const double z_hand = (T_C_W * blob.ends_W[hand_end]).z();
    const double z_face = (T_C_W * blob.ends_W[1 - hand_end]).z();
    depth_gap[joined_area > 0.0 ? 0 : 1] = z_face - z_hand;
    if (joined_area > 0.0) {
      // Both ends are on the spheres' near surfaces, which are up to a radius in front.
      EXPECT_NEAR(z_face, face.z() - 0.05, 0.1);
      EXPECT_NEAR(z_hand, hand.z() - 0.04, 0.1);
    }
  }
  EXPECT_GT(depth_gap[0], 0.25);
  EXPECT_NEAR(depth_gap[1], 0.0, 1e-9) << "one disparity for the whole blob";
}

// Messi's face in messi5.jpg (548x342), read off the picture by eye: eyes-to-mouth box centred
// near (244, 112), about 37 px wide. The cascade also fires on the crowd behind him.
const cv::Point2d kMessiFaceCentre(244.0, 112.0);
constexpr double kMessiFaceWidth = 37.0;

cv::Mat messi_grey() {
  const std::string image = "/usr/share/doc/opencv-doc/examples/data/messi5.jpg";
  const cv::Mat bgr = cv::imread(image);
  if (bgr.empty()) return {};
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

int find_face_near(const Faces& faces, cv::Point2d centre, double width) {
  for (int i = 0; i < faces.count; ++i) {
    const cv::Rect& f = faces.boxes[i];
    const cv::Point2d c(f.x + f.width / 2.0, f.y + f.height / 2.0);
    if (cv::norm(c - centre) < 0.35 * width && f.width > 0.6 * width && f.width < 1.6 * width) {
      return i;
    }
  }
  return -1;
}

TEST(FaceDetector, FindsTheFaceInMessi) {
  const cv::Mat grey = messi_grey();
  ASSERT_FALSE(grey.empty()) << "install opencv-doc for messi5.jpg";
  FaceDetector detector;
  Faces faces;
  detector.process(grey, faces);
  EXPECT_GE(find_face_near(faces, kMessiFaceCentre, kMessiFaceWidth), 0);
}

TEST(FaceDetector, RegionSearchFindsAFaceTooSmallForTheCascadeWindow) {
  const cv::Mat grey = messi_grey();
  ASSERT_FALSE(grey.empty());
  FaceDetector detector;
  // Shrink the picture until the face is ~18 px wide, below the cascade's 24 px window.
  const double shrink = 18.0 / kMessiFaceWidth;
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), shrink, shrink, cv::INTER_AREA);
  const cv::Point2d centre = kMessiFaceCentre * shrink;
  const int expected = static_cast<int>(kMessiFaceWidth * shrink);
  Faces whole;
  detector.process(small, whole);
  EXPECT_LT(find_face_near(whole, centre, expected), 0) << "the whole-image search found it";
  Faces found;
  detector.process_region(
      small,
      cv::Rect(static_cast<int>(centre.x) - 2 * expected, static_cast<int>(centre.y) - 2 * expected,
               4 * expected, 4 * expected),
      expected, found);
  EXPECT_GE(find_face_near(found, centre, expected), 0);
}

TEST(FaceDetector, MissingCascadeIsAClearError) {
  FaceDetectorConfig config;
  config.cascade = "/nonexistent/cascade.xml";
  try {
    FaceDetector detector(config);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cascade.xml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("opencv-data"), std::string::npos);
  }
  FaceDetector detector;
  Faces faces;
  EXPECT_THROW(detector.process(cv::Mat(), faces), std::invalid_argument);
}

TEST(Colour, BhattacharyyaDistanceMatchesHandValues) {
  ColourHistogram p{}, q{};
  p[0] = 1.0f;
  EXPECT_NEAR(bhattacharyya_distance(p, p), 0.0f, 1e-6);
  q[1] = 1.0f;
  EXPECT_NEAR(bhattacharyya_distance(p, q), 1.0f, 1e-6);
  q[0] = 0.5f;
  q[1] = 0.5f;
  EXPECT_NEAR(bhattacharyya_distance(p, q), std::sqrt(1.0 - std::sqrt(0.5)), 1e-6);
}

TEST(Colour, RoiHistogramCountsTheColoursUnderTheSegment) {
  const testing::Scene scene;
  const model::State x = scene.test_state();
  PreprocessedFrame f;
  scene.render(x, f);
  ColourPrepare prepare;
  ColourMeasurement m;
  prepare.process(f, m);
  EXPECT_FALSE(m.available()) << "no reference before lock";
  model::ModelView view;
  scene.project(x, model::PartMask::kFullBody, view);
  ColourHistogram h;
  ASSERT_TRUE(colour_roi_histogram(view, m, 0, h));
  // The torso ROI sits on the shirt: its bin must dominate.
  const cv::Scalar s = testing::kShirtBgr;
  const double sum = s[0] + s[1] + s[2];
  const int bin =
      std::min(kChromaBins - 1, static_cast<int>(s[2] * kChromaBins / sum)) * kChromaBins +
      std::min(kChromaBins - 1, static_cast<int>(s[1] * kChromaBins / sum));
  EXPECT_GT(h[bin], 0.9f);
  EXPECT_EQ(prepare.learn_reference(view, m), kColourRoiCount);
  prepare.process(f, m);
  ASSERT_TRUE(m.available());
  EXPECT_NEAR(*colour_score(view, m), 0.0f, 1e-3);
  prepare.clear_reference();
  prepare.process(f, m);
  EXPECT_FALSE(colour_score(view, m).has_value());
}

TEST(Blobs3D, AnOccludedPalmCostsTheHiddenConstantAndExplainsNoBlob) {
  // A hand blob 0.1 m from the model's left hand.
  const Blobs3DMeasurement m =
      head_and_hand_blobs(Eigen::Vector3d(0.0, -0.4, 2.5), {Eigen::Vector3d(0.3, 0.0, 2.4)});
  model::ModelView view;
  view.head_W = m.head_W;
  view.hand_l_W = Eigen::Vector3d(0.3, 0.1, 2.4);
  view.hand_r_W = Eigen::Vector3d(-0.3, 0.0, 2.4);  // nothing near: truncated
  // Head 0, left 0.1, right 0.5, and the blob explained by the left hand at 0.1.
  EXPECT_NEAR(*blobs3d_score(view, m, true, true), (0.0f + 0.1f + 0.5f + 0.1f) / 4.0f, 1e-5);
  // The left palm behind a table: it costs hidden_part_m and the blob stays unexplained (its
  // distance to the right hand, truncated).
  view.cameras[0].hand_l_occluded = true;
  EXPECT_NEAR(*blobs3d_score(view, m, true, true), (0.0f + 0.25f + 0.5f + 0.5f) / 4.0f, 1e-5);
}

TEST(Blobs3D, StaticBlobsBelowTheHeadHoldARestingHandWhileLockedAndNeedNoExplaining) {
  // The face is the only blob that moved; a still hand at the hip and still skin at head height.
  Blobs3DMeasurement m = head_and_hand_blobs(Eigen::Vector3d(0.0, -0.4, 2.5), {});
  m.points[1].p_W = Eigen::Vector3d(0.3, 0.3, 2.5);
  m.points[2].p_W = Eigen::Vector3d(0.3, -0.35, 2.5);
  m.point_count = 3;
  m.static_hand_candidates = {1, 2};
  m.static_hand_candidate_count = 2;
  model::ModelView view;
  view.head_W = m.head_W;
  view.hand_l_W = Eigen::Vector3d(0.3, 0.35, 2.5);  // 5 cm from the still hand
  view.hand_r_W = Eigen::Vector3d(-0.3, 0.3, 2.5);  // 0.6 m from it: truncated
  // Without the static blobs no blob is left for the hands: the head alone scores.
  EXPECT_NEAR(*blobs3d_score(view, m, true, true, false), 0.0f, 1e-6);
  // With them the left hand rests on the still one; neither still blob adds a term to explain.
  EXPECT_NEAR(*blobs3d_score(view, m, true, true, true), (0.0f + 0.05f + 0.5f) / 3.0f, 1e-5);
  // Still skin at head height (hair, a poster, the face itself) holds no hand.
  view.hand_l_W = Eigen::Vector3d(0.3, -0.3, 2.5);
  EXPECT_NEAR(*blobs3d_score(view, m, true, true, true), (0.0f + 0.5f + 0.5f) / 3.0f, 1e-5);
}

}  // namespace
}  // namespace hmc::cues
