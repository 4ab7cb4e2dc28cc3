#include "bftsmpc/planner/prediction.hpp"

#include "bftsmpc/common/check.hpp"

namespace bftsmpc::planner {

NoiseModel default_noise_model(TpType type) {
  NoiseModel n;
  n.sigma_0 = Eigen::Vector4d(0.25, 0.25, 0.028, 0.028).asDiagonal();
  switch (type) {
    case TpType::vehicle: n.sigma_w = Eigen::Vector2d(0.44, 0.09).asDiagonal(); break;
    case TpType::cyclist: n.sigma_w = Eigen::Vector2d(0.2, 0.09).asDiagonal(); break;
    case TpType::pedestrian: n.sigma_w = Eigen::Vector2d(0.05, 0.05).asDiagonal(); break;
  }
  return n;
}

Eigen::Matrix<double, 2, 4> default_feedback_gain() {
  Eigen::Matrix<double, 2, 4> k;
  k << 0.0, -0.55, 0.0, 0.0, 0.0, 0.0, -0.63, -1.15;
  return k;
}

Eigen::Matrix4d double_integrator_a(double t) {
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a(0, 1) = t;
  a(2, 3) = t;
  return a;
}

Eigen::Matrix<double, 4, 2> double_integrator_b(double t) {
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(0, 0) = 0.5 * t * t;
  b(1, 0) = t;
  b(2, 1) = 0.5 * t * t;
  b(3, 1) = t;
  return b;
}

std::vector<Eigen::Matrix4d> propagate_covariance(const Eigen::Matrix4d& sigma_0, const NoiseModel& noise,
                                                  const Eigen::Matrix<double, 2, 4>& gain, double t, int steps) {
  BFTSMPC_CHECK(t > 0.0 && steps >= 0, "sample_time_s=" << t << " steps=" << steps);
  const Eigen::Matrix<double, 4, 2> b = double_integrator_b(t);
  const Eigen::Matrix4d acl = double_integrator_a(t) + b * gain;
  const Eigen::Matrix4d q = b * noise.sigma_w * b.transpose();
  std::vector<Eigen::Matrix4d> out;
  out.reserve(static_cast<size_t>(steps));
  Eigen::Matrix4d s = sigma_0;
  for (int k = 0; k < steps; ++k) {
    s = acl * s * acl.transpose() + q;
    s = 0.5 * (s + s.transpose()).eval();
    out.push_back(s);
  }
  return out;
}

CandidatePrediction predict_along_reference(const Eigen::Vector4d& tp_state, const std::vector<Eigen::Vector4d>& reference,
                                            const std::vector<Eigen::Vector2d>& reference_accel, const NoiseModel& noise,
                                            const Eigen::Matrix<double, 2, 4>& gain, double t, int steps) {
  BFTSMPC_CHECK(t > 0.0 && steps >= 0, "sample_time_s=" << t << " steps=" << steps);
  BFTSMPC_CHECK(reference.size() >= static_cast<size_t>(steps), "reference.size()=" << reference.size() << " steps=" << steps);
  BFTSMPC_CHECK(reference_accel.empty() || reference_accel.size() >= static_cast<size_t>(steps),
                "reference_accel.size()=" << reference_accel.size() << " steps=" << steps);
  const Eigen::Matrix4d a = double_integrator_a(t);
  const Eigen::Matrix<double, 4, 2> b = double_integrator_b(t);
  const std::vector<Eigen::Matrix4d> cov = propagate_covariance(noise.sigma_0, noise, gain, t, steps);
  CandidatePrediction p;
  p.positions_m.reserve(static_cast<size_t>(steps));
  p.position_covariance_m2.reserve(static_cast<size_t>(steps));
  Eigen::Vector4d xi = tp_state;
  for (int k = 0; k < steps; ++k) {
    Eigen::Vector2d u = gain * (xi - reference[static_cast<size_t>(k)]);
    if (!reference_accel.empty()) u += reference_accel[static_cast<size_t>(k)];
    xi = a * xi + b * u;
    p.positions_m.emplace_back(xi(0), xi(2));
    const Eigen::Matrix4d& s = cov[static_cast<size_t>(k)];
    Eigen::Matrix2d sp;
    sp << s(0, 0), s(0, 2), s(2, 0), s(2, 2);
    p.position_covariance_m2.push_back(sp);
  }
  return p;
}

CandidatePrediction predict_lane_candidate(const Eigen::Vector4d& tp_state, TpType type, double target_y_m,
                                           double target_vx_mps, double t, int steps) {
  std::vector<Eigen::Vector4d> ref;
  ref.reserve(static_cast<size_t>(steps));
  for (int k = 0; k < steps; ++k) ref.emplace_back(tp_state(0) + target_vx_mps * t * k, target_vx_mps, target_y_m, 0.0);
  return predict_along_reference(tp_state, ref, {}, default_noise_model(type), default_feedback_gain(), t, steps);
}

}  // namespace bftsmpc::planner
