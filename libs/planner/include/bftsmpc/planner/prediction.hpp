#pragma once
// TP prediction along a candidate's reference trajectory with covariance propagation
// (docs/maths.md §5): the TP is a double integrator with sample time T that follows the reference
// with feedback u = u_ref + K (xi - xi_ref) and input noise w ~ N(0, Sigma_w):
//   Sigma_{k+1} = (A + B K) Sigma_k (A + B K)^T + B Sigma_w B^T.
// State order xi = [x, v_x, y, v_y]. Pure functions, thread-safe.

#include <Eigen/Core>
#include <vector>

#include "bftsmpc/planner/types.hpp"

namespace bftsmpc::planner {

/// Noise model of one TP type.
struct NoiseModel {
  Eigen::Matrix2d sigma_w;  ///< input (acceleration) noise covariance [m^2/s^4]
  Eigen::Matrix4d sigma_0;  ///< initial state covariance
};

/// The group's defaults: vehicle Sigma_w = diag(0.44, 0.09), cyclist diag(0.2, 0.09),
/// pedestrian diag(0.05, 0.05); Sigma_0 = diag(0.25, 0.25, 0.028, 0.028) for all (not in the
/// paper for cyclist/pedestrian).
NoiseModel default_noise_model(TpType type);

/// K = [[0, -0.55, 0, 0], [0, 0, -0.63, -1.15]] (the group's default).
Eigen::Matrix<double, 2, 4> default_feedback_gain();

/// Double-integrator matrices of sample time T.
Eigen::Matrix4d double_integrator_a(double sample_time_s);
Eigen::Matrix<double, 4, 2> double_integrator_b(double sample_time_s);

/// Sigma_1..Sigma_N (N entries) from Sigma_0. Precondition: sample_time_s > 0, steps >= 0
/// (checked: BFTSMPC_CHECK).
std::vector<Eigen::Matrix4d> propagate_covariance(const Eigen::Matrix4d& sigma_0, const NoiseModel& noise,
                                                  const Eigen::Matrix<double, 2, 4>& gain, double sample_time_s,
                                                  int steps);

/// Predicts a TP from its measured state along a reference trajectory.
///  - reference[k] for k = 0..steps-1 is the reference state xi_ref,k = [x, v_x, y, v_y] the TP
///    tracks while moving from step k to k+1; reference_accel[k] its feed-forward acceleration
///    (may be empty: zero). reference must have >= steps entries.
///  - the nominal mean follows xi_{k+1} = A xi_k + B (u_ref,k + K (xi_k - xi_ref,k)).
/// Returns positions and position covariances for k = 1..steps. Preconditions checked.
CandidatePrediction predict_along_reference(const Eigen::Vector4d& tp_state, const std::vector<Eigen::Vector4d>& reference,
                                            const std::vector<Eigen::Vector2d>& reference_accel, const NoiseModel& noise,
                                            const Eigen::Matrix<double, 2, 4>& gain, double sample_time_s, int steps);

/// Convenience: a reference moving at constant speed target_vx_mps along the line y = target_y_m,
/// starting at the TP's x (lane keeping when target_y is the TP's lane centre, a lane change
/// when it is another lane's centre: the feedback shapes the change). Uses the type's default
/// noise and default gain.
CandidatePrediction predict_lane_candidate(const Eigen::Vector4d& tp_state, TpType type, double target_y_m,
                                           double target_vx_mps, double sample_time_s, int steps);

}  // namespace bftsmpc::planner
