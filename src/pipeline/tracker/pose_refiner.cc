#include "pipeline/tracker/pose_refiner.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hmc::pipeline {

namespace {

// The distance transform at (u, v), px, bilinear, with its image gradient (px per px); false
// off the image (one pixel kept clear for the gradient).
bool sample_distance(const cv::Mat& dt, double u, double v, double& value, double& du, double& dv) {
  if (u < 1.0 || v < 1.0 || u >= dt.cols - 2.0 || v >= dt.rows - 2.0) return false;
  const int iu = static_cast<int>(u), iv = static_cast<int>(v);
  const double fu = u - iu, fv = v - iv;
  const auto at = [&](int c, int r) { return static_cast<double>(dt.at<float>(r, c)); };
  const double d00 = at(iu, iv), d10 = at(iu + 1, iv), d01 = at(iu, iv + 1),
               d11 = at(iu + 1, iv + 1);
  value = (1 - fu) * (1 - fv) * d00 + fu * (1 - fv) * d10 + (1 - fu) * fv * d01 + fu * fv * d11;
  du = (1 - fv) * (d10 - d00) + fv * (d11 - d01);
  dv = (1 - fu) * (d01 - d00) + fu * (d11 - d10);
  return true;
}

constexpr std::array<int, 6> kArmSegments = {model::kUpperArmL, model::kForearmL, model::kHandL,
                                             model::kUpperArmR, model::kForearmR, model::kHandR};

}  // namespace

PoseRefiner::PoseRefiner(const model::BodyModel& body, const PoseRefinerConfig& config)
    : body_(body), config_(config) {
  sampling_.max_samples = config.max_points;
  points_W_.reserve(static_cast<std::size_t>(config.max_points));
}

double PoseRefiner::surface_distance(int segment, const Eigen::Vector3d& q_W,
                                     const model::PointJacobian* J_attached, Row* row) const {
  const model::Cone& cone = body_.cones()[static_cast<std::size_t>(segment)];
  const Eigen::Isometry3d& T_W_S = pose_.T_W_S[static_cast<std::size_t>(segment)];
  const Eigen::Vector3d q_S = T_S_W_[static_cast<std::size_t>(segment)] * q_W;
  const double length = cone.y1 - cone.y0;
  // Cones run either way along y (the torso and head upwards, -y).
  const double t_free = std::abs(length) > 1e-9 ? (q_S.y() - cone.y0) / length : 0.0;
  const double t = std::clamp(t_free, 0.0, 1.0);
  const bool interior = t_free > 0.0 && t_free < 1.0;
  const Eigen::Vector3d e = q_S - Eigen::Vector3d(0.0, cone.y0 + t * length, 0.0);
  const double norm = e.norm();
  if (norm < 1e-9) return std::numeric_limits<double>::infinity();
  const double k = cone.depth_ratio;
  const double dr = cone.r1 - cone.r0;
  const double rx = cone.r0 + t * dr;
  const double rho = std::hypot(e.x(), e.z());
  const double sq = std::sqrt(e.x() * e.x() + e.z() * e.z() / (k * k));
  const double shape = rho > 1e-9 ? rho / sq : 1.0;  // R / rx, 1 along x, k along z
  const double distance = norm - rx * shape;
  if (J_attached == nullptr || row == nullptr) return distance;
  // The point's velocity in S when the body moves (q stays put in W): -R_S_W J(q attached).
  const Eigen::Matrix<double, 3, model::kStateDim> dq = -(T_W_S.linear().transpose() * *J_attached);
  // Within the axis' span c follows q's y, so e loses its y rate and t moves with it.
  Eigen::Matrix<double, 3, model::kStateDim> de = dq;
  Row dt = Row::Zero();
  if (interior) {
    dt = dq.row(1) / length;
    de.row(1).setZero();
  }
  const Row dnorm = (e.transpose() / norm) * de;
  Row dshape = Row::Zero();
  if (rho > 1e-9) {
    const Row drho = (e.x() * de.row(0) + e.z() * de.row(2)) / rho;
    const Row dsq = (e.x() * de.row(0) + e.z() / (k * k) * de.row(2)) / sq;
    dshape = drho / sq - rho * dsq / (sq * sq);
  }
  *row = dnorm - (dr * dt * shape + rx * dshape);
  return distance;
}

double PoseRefiner::accumulate(const model::State& x, const model::State& x0,
                               const Eigen::Isometry3d& T_C_W,
                               const cues::PersonMeasurement& person, Hessian* H, model::State* g,
                               int* points) {
  body_.pose(x, pose_);
  for (std::size_t s = 0; s < T_S_W_.size(); ++s) T_S_W_[s] = pose_.T_W_S[s].inverse();
  const double w = 1.0 / (config_.sigma_m * config_.sigma_m);
  const double trunc = config_.inlier_m;
  double cost = 0.0;
  int used = 0;
  Row row;
  const auto add = [&](double r, const Row* jac) {
    cost += 0.5 * w * r * r;
    if (H == nullptr || jac == nullptr) return;
    H->noalias() += w * jac->transpose() * *jac;
    *g += w * r * jac->transpose();
  };

  // Data -> model: each region point against the nearest capsule surface. In the segment
  // frame S the point is q_S, its nearest axis point c_S = (0, y(t), 0) and e = q_S - c_S; the
  // cross-section's radius towards e is R = rx(t) rho / s, with rho = |(ex, ez)|, rx(t) the
  // cone's semi-axis along x, k its depth ratio and s = |(ex, ez / k)| (an ellipse); the
  // residual is |e| - R.
  const auto& cones = body_.cones();
  for (const Eigen::Vector3d& q_W : points_W_) {
    double best = std::numeric_limits<double>::infinity();
    int best_segment = -1;
    for (int s = 0; s < model::kSegmentCount; ++s) {
      const double d = surface_distance(s, q_W, nullptr, nullptr);
      if (d < best) {
        best = d;
        best_segment = s;
      }
    }
    if (best_segment < 0) continue;
    if (std::abs(best) >= trunc) {
      add(trunc, nullptr);
      continue;
    }
    ++used;
    if (H != nullptr) {
      body_.point_jacobian(x, pose_, static_cast<model::Segment>(best_segment), q_W, jacobian_);
      surface_distance(best_segment, q_W, &jacobian_, &row);
    }
    add(best, &row);
  }

  // Model -> region: the arms' axes where their capsule sticks out of the region (only the
  // best candidate has a distance transform).
  if (with_distance_) {
    const cv::Mat& dt = person.best_distance;
    const double fx = person.fx, fy = person.fy, cx = person.cx, cy = person.cy;
    const double cap = 2.0 * trunc;
    for (const int s : kArmSegments) {
      const model::Cone& cone = cones[static_cast<std::size_t>(s)];
      const Eigen::Isometry3d& T_W_S = pose_.T_W_S[static_cast<std::size_t>(s)];
      for (const double t : {1.0 / 6.0, 0.5, 5.0 / 6.0}) {
        const Eigen::Vector3d p_S(0.0, cone.y0 + t * (cone.y1 - cone.y0), 0.0);
        const Eigen::Vector3d p_W = T_W_S * p_S;
        const Eigen::Vector3d p_C = T_C_W * p_W;
        if (p_C.z() < 0.1) continue;
        const double u = fx * p_C.x() / p_C.z() + cx, v = fy * p_C.y() / p_C.z() + cy;
        double value = 0.0, du = 0.0, dv = 0.0;
        if (!sample_distance(dt, u, v, value, du, dv)) {
          add(cap, nullptr);
          continue;
        }
        const double radius = cone.r0 + t * (cone.r1 - cone.r0);
        // e = dt z / fx - r: the image distance out of the region, in metres at the depth.
        const double e = value * p_C.z() / fx - radius;
        if (e <= 0.0) continue;
        if (e >= cap) {
          add(cap, nullptr);
          continue;
        }
        if (H != nullptr) {
          // d/dp_C of dt(u(p), v(p)) z / fx, with u = fx x / z + cx and v = fy y / z + cy.
          const double z = p_C.z(), dv_scaled = dv * fy / fx;
          Eigen::Matrix<double, 1, 3> de_dp;
          de_dp << du, dv_scaled, -(du * p_C.x() + dv_scaled * p_C.y()) / z + value / fx;
          body_.point_jacobian(x, pose_, static_cast<model::Segment>(s), p_W, jacobian_);
          row = de_dp * T_C_W.linear() * jacobian_;
        }
        add(e, &row);
      }
    }
  }

  // The prior: the filter's estimate.
  for (int k = 0; k < model::kStateDim; ++k) {
    const double sigma = model::is_angle(k) ? config_.prior_angle_rad : config_.prior_position_m;
    const double r = (x[k] - x0[k]) / sigma;
    cost += 0.5 * r * r;
    if (H != nullptr) {
      (*H)(k, k) += 1.0 / (sigma * sigma);
      (*g)[k] += r / sigma;
    }
  }
  if (points != nullptr) *points = used;
  return cost;
}

double PoseRefiner::cost(const model::State& x, const model::State& x0,
                         const Eigen::Isometry3d& T_C_W, const cues::PersonMeasurement& person,
                         model::State* gradient) {
  if (gradient == nullptr) return accumulate(x, x0, T_C_W, person, nullptr, nullptr, nullptr);
  Hessian H = Hessian::Zero();
  gradient->setZero();
  return accumulate(x, x0, T_C_W, person, &H, gradient, nullptr);
}

void PoseRefiner::refine(const RefineInput& in, RefineOutput& out) {
  out.state = in.state;
  out.refined = false;
  out.points = 0;
  out.region_points = 0;
  out.cost_before = out.cost_after = 0.0;
  points_W_.clear();
  if (in.person == nullptr) return;
  const cues::PersonMeasurement& person = *in.person;
  cues::silhouette_samples(person, sampling_, region_, in.candidate);
  if (!region_.valid || region_.samples.empty()) return;
  const Eigen::Isometry3d T_W_C = in.T_C_W.inverse();
  // Hole pixels carry the region's median depth: an estimate, good for the silhouette but not
  // for the surface, so only measured depths become points.
  const uint8_t label =
      static_cast<uint8_t>(person.candidates[static_cast<std::size_t>(in.candidate)].label);
  with_distance_ = in.candidate == 0;
  for (const cues::SilhouetteSample& s : region_.samples) {
    const int u = static_cast<int>(s.u), v = static_cast<int>(s.v);
    if (person.labels.at<uint8_t>(v, u) != label || person.depth.at<float>(v, u) <= 0.0f) continue;
    const double z = s.z;
    const Eigen::Vector3d q_C((s.u - person.cx) * z / person.fx, (s.v - person.cy) * z / person.fy,
                              z);
    points_W_.push_back(T_W_C * q_C);
  }

  out.region_points = static_cast<int>(points_W_.size());
  model::State x = in.state;
  Hessian H = Hessian::Zero();
  model::State g = model::State::Zero();
  int points = 0;
  double current = accumulate(x, in.state, in.T_C_W, person, &H, &g, &points);
  out.cost_before = current;
  double lambda = 1e-3;
  Hessian H_new;
  model::State g_new;
  for (int it = 0; it < config_.iterations; ++it) {
    Hessian A = H;
    A.diagonal() *= 1.0 + lambda;
    const model::State step = -A.ldlt().solve(g);
    model::State candidate = x + step;
    body_.limits().clamp(candidate);
    H_new.setZero();
    g_new.setZero();
    int points_new = 0;
    const double next =
        accumulate(candidate, in.state, in.T_C_W, person, &H_new, &g_new, &points_new);
    if (next < current) {
      x = candidate;
      current = next;
      H = H_new;
      g = g_new;
      points = points_new;
      lambda *= 0.3;
      out.refined = true;
    } else {
      lambda *= 10.0;
    }
  }
  out.state = x;
  out.points = points;
  out.cost_after = current;
}

}  // namespace hmc::pipeline
