#pragma once
// The world stepper: moves the traffic participants (TPs) along the behaviour they actually
// follow (with seeded motion noise), produces what the sensors see (noisy TP states, the nominal
// prediction of every candidate from the measured state, evidence samples per source), applies
// the EV's command through the double integrator, and scores the result (metrics.hpp).
//
// It knows nothing about how a command is decided: the in-process pipeline (pipeline.hpp) or the
// DDS services of issue 6 sit between observe() and step().
//
// Determinism: for a given scenario and seed every run is identical. TP motion, observation noise
// and each evidence source draw from separate random streams, so the TPs' motion does not depend
// on the EV's behaviour (every method meets the same traffic) — except for TPs with
// `yield_to_ev` (TpSpec), whose longitudinal motion reacts to the EV (IDM); their noise draws stay
// aligned all the same.
// Thread-safety: not thread-safe (one World per run).

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/scenario/metrics.hpp"
#include "bftsmpc/scenario/scenario.hpp"

namespace bftsmpc::scenario {

/// True state of one TP.
struct TpTruth {
  Vec2 position_m;
  Vec2 velocity_mps;
  double heading_rad = 0.0;
  std::size_t followed_candidate = 0;
};

/// What the EV's sensors report about one TP, and the nominal prediction of each of its
/// candidates from that report (k = 1..N, positions and world-frame position covariances).
struct TpObservation {
  std::size_t tp = 0;
  Vec2 position_m;
  Vec2 velocity_mps;
  double heading_rad = 0.0;
  /// Footprint extents along world x and y at the measured heading (what the planner's
  /// axis-aligned ellipse uses as length / width).
  double extent_x_m = 0.0;
  double extent_y_m = 0.0;
  std::vector<planner::CandidatePrediction> candidates;
};

/// One piece of evidence about one TP from one source.
///  - scripted: the source's opinion (singleton masses in candidate order + uncertainty μ);
///  - measurement: the signed lateral offset (m) of the source's noisy position measurement from
///    each candidate's path — the likelihood input ŷ_j − z of docs/maths.md §2.
struct EvidenceSample {
  std::size_t source = 0;
  std::size_t tp = 0;
  EvidenceKind kind = EvidenceKind::scripted;
  std::vector<double> masses;
  double uncertainty = 0.0;
  std::vector<double> candidate_offsets_m;
};

/// Everything the decision pipeline gets at step k (time t = k T).
struct Observation {
  int step = 0;
  double time_s = 0.0;
  EgoState ego;
  /// Input the world applied during the previous step (zero at step 0): the planner's u_{-1} of
  /// cost (10). Differs from the planner's own last u0 when the world reused an older command
  /// (real-time mode, late planner).
  Command last_applied;
  std::vector<TpObservation> tps;
  std::vector<EvidenceSample> evidence;
};

/// EV double integrator, exact discretisation with zero-order-hold input over T:
/// x+ = x + T v_x + T²/2 a_x, v_x+ = v_x + T a_x (same for y).
EgoState ego_dynamics(const EgoState& s, const Command& u, double step_s);

/// The EV's footprint: its rectangle at its centre, heading from its velocity (0 when it nearly
/// stands: |v_x|, |v_y| < 0.1 m/s).
OrientedRect ego_footprint(const EgoState& ev, const EgoSpec& spec);

/// Nominal predictions of every candidate of a TP from its measured state (k = 1..steps), with
/// anchoring as in CandidateSpec::anchor, the TP model's tracking feedback and the planner's
/// covariance propagation (docs/maths.md §5) carried out in each path's Frenet frame and rotated into
/// the world. `paths[c]` is candidate c's path.
std::vector<planner::CandidatePrediction> predict_candidates(const TpSpec& tp, const std::vector<Path>& paths,
                                                             const TpModelSpec& model, Vec2 position_m,
                                                             Vec2 velocity_mps, double step_s, int steps);

/// What is ahead of a yielding TP (YieldSpec): bumper gap along the TP's path (m; <= 0 when the
/// footprints already overlap along it) and the speed of the one ahead along the path (m/s; the IDM's
/// approach rate is Δv = v_TP − ahead_speed_mps).
struct IdmAhead {
  double gap_m = 0.0;
  double ahead_speed_mps = 0.0;
};

/// Treiber's IDM acceleration (YieldSpec's equation) of a TP at speed `speed_mps` (>= 0) with
/// desired speed `desired_speed_mps` (> 0, checked); `ahead` absent: free road. A gap <= 0 gives
/// −max_decel; the result is clipped to [−max_decel, max_accel].
double idm_acceleration(const YieldSpec& idm, double speed_mps, double desired_speed_mps,
                        const std::optional<IdmAhead>& ahead);

/// The EV as what is ahead of a TP at arc length `tp_s_m` on `path` with footprint `tp_length_m` ×
/// `tp_width_m`: present when the EV's footprint `ev` (oriented rectangle, velocity `ev_velocity_mps`)
/// is in the TP's corridor (|offset of the EV's centre| < the EV's half-extent across the path +
/// tp_width_m / 2 + lateral_margin_m) and its centre is ahead of the TP's along the path. The gap is
/// measured between the footprints' extents along the path's tangent at the EV; the EV's speed is
/// its velocity along that tangent.
std::optional<IdmAhead> ev_ahead_in_path(const Path& path, double tp_s_m, double tp_length_m, double tp_width_m,
                                      const OrientedRect& ev, Vec2 ev_velocity_mps, double lateral_margin_m);

class World {
 public:
  /// Precondition: `scenario` came from load_scenario / parse_scenario (validated).
  /// `seed` replaces scenario.seed (the CLI's --seed); `weights` define J_sim.
  World(const Scenario& scenario, std::uint64_t seed, const CostWeights& weights);

  int step_index() const { return step_; }
  double time_s() const { return step_ * scenario_.simulation.step_s; }
  bool done() const { return step_ >= scenario_.simulation.steps; }
  const Scenario& scenario() const { return scenario_; }
  const EgoState& ego() const { return ego_; }
  const std::vector<TpTruth>& tps() const { return tps_; }

  /// The sensors' view of the current step. Call once per step, before step(): it draws from the
  /// observation / evidence random streams.
  Observation observe();

  /// Applies `u` to the EV, moves the TPs by one step, evaluates the metrics at the new time and
  /// returns them. Precondition: !done(); u finite (checked).
  StepMetrics step(const Command& u);

  const MetricsAccumulator& metrics() const { return metrics_; }

 private:
  struct TpMotion {
    std::size_t candidate = 0;
    double s = 0, vs = 0, d = 0, vd = 0;  // Frenet state on the followed candidate's path
  };
  void switch_to(std::size_t tp, std::size_t candidate);
  /// Along-path acceleration of a yielding TP towards `ev` (the EV at the start of the step).
  double yield_acceleration(std::size_t tp, const EgoState& ev) const;
  void update_truth(std::size_t tp);
  void replay_truth(std::size_t tp, double time_s);  // TPs with recorded behaviour (replay.hpp)

  Scenario scenario_;
  std::vector<std::vector<Path>> paths_;  // [tp][candidate]
  EgoState ego_;
  std::vector<TpTruth> tps_;
  std::vector<TpMotion> motion_;
  int step_ = 0;
  std::mt19937_64 motion_rng_, observation_rng_;
  std::vector<std::mt19937_64> evidence_rng_;  // one per source
  CostWeights weights_;
  Command last_u_{};
  double cumulative_cost_ = 0.0;
  MetricsAccumulator metrics_;
};

}  // namespace bftsmpc::scenario
