#pragma once
// The scenario model: road, ego vehicle, traffic participants (TPs) with candidate trajectories and
// the behaviour they actually follow, evidence sources, simulation length, seed and the method's
// parameters. `load_scenario` reads the YAML format of docs/scenarios.md strictly: every key is
// required, unknown keys are errors, and ALL problems are reported at once, each as
// "FILE:LINE: key.path: what is wrong".
//
// Units: metres, seconds, m/s, m/s². Coordinates: x longitudinal, y lateral (left positive).
// Thread-safety: plain value types; the loader is a pure function.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bftsmpc/planner/config.hpp"
#include "bftsmpc/planner/types.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/scenario/geometry.hpp"

namespace bftsmpc::scenario {

struct SimulationSpec {
  /// Control / simulation period T (s), > 0. The paper: 0.2 s.
  double step_s = 0.2;
  /// Number of closed-loop steps N_sim, >= 1.
  int steps = 100;
};

struct Lane {
  std::string name;
  double centre_y_m = 0.0;
};

/// A drawn line of the road (plots only): "solid" edges, "dashed" lane separators.
struct Marking {
  std::string style;
  std::vector<Vec2> points;
};

/// A lanelet of an imported road network (plots and recordings only): its id and both bounds, in
/// the scenario frame.
struct LaneletOutline {
  std::string id;
  std::vector<Vec2> left;
  std::vector<Vec2> right;
};

/// Where the scenario frame sits in an imported file's map: scenario point p is the map point
/// origin + R(heading) p.
struct MapFrame {
  Vec2 origin_m;
  double heading_rad = 0.0;
};

struct RoadSpec {
  std::vector<Lane> lanes;
  std::vector<Marking> markings;
  /// Imported road networks (CommonRoad): every lanelet, and the map frame; empty / nullopt for YAML.
  std::vector<LaneletOutline> lanelets;
  std::optional<MapFrame> map_frame;
  /// Index into `lanes`, or an error naming the lane.
  std::optional<std::size_t> lane_index(const std::string& name) const;
};

/// Interval [lo, hi], lo <= hi.
struct Bounds {
  double lo = 0.0;
  double hi = 0.0;
};

/// EV state ξ = [x, v_x, y, v_y] (docs/maths.md §5).
struct EgoState {
  double x_m = 0.0;
  double vx_mps = 0.0;
  double y_m = 0.0;
  double vy_mps = 0.0;
};

/// EV input u = [a_x, a_y].
struct Command {
  double ax_mps2 = 0.0;
  double ay_mps2 = 0.0;
};

struct EgoLimits {
  Bounds y_m;      ///< lateral position of the EV's centre (road edges minus half its width)
  Bounds vx_mps;   ///< longitudinal velocity
  Bounds vy_mps;   ///< lateral velocity
  Bounds ax_mps2;  ///< longitudinal acceleration
  Bounds ay_mps2;  ///< lateral acceleration
};

struct EgoSpec {
  double length_m = 5.0;
  double width_m = 2.0;
  EgoState initial;
  /// Reference longitudinal speed v_ref of the cost (10).
  double v_ref_mps = 30.0;
  /// Lane whose centre is y_lane of the cost (10); index into RoadSpec::lanes.
  std::size_t reference_lane = 0;
  EgoLimits limits;
};

enum class TpType { vehicle, cyclist, pedestrian };
const char* to_string(TpType type);
/// The planner's name for the same kind of TP.
planner::TpType to_planner(TpType type);

/// How a candidate's nominal prediction starts (docs/scenarios.md, "Anchoring"):
///  - path: on the path (offset 0), at the projection of the measured position, moving along the
///    path at the measured speed — a keep-lane candidate along the lane centre;
///  - measured: from the measured state in the path's Frenet frame (offset and lateral velocity
///    kept), converging to the path with the TP tracking feedback — a lane change from where the
///    TP is now;
///  - progress: on the path (offset 0) at the arc length the TP has covered along the candidate it
///    matches best (smallest offset), moving at the measured speed — for branching paths that
///    share their first point (an intersection): before the branch every candidate is where the
///    TP is; after it, a candidate the TP did not take is where the TP would be had it taken it.
enum class Anchor { path, measured, progress };
const char* to_string(Anchor anchor);

struct CandidateSpec {
  std::string name;
  Anchor anchor = Anchor::path;
  /// Speed the TP tracks along this candidate (m/s, >= 0).
  double speed_mps = 0.0;
  std::vector<Vec2> path;  ///< >= 2 distinct points
};

/// From time `from_s` on, the TP follows candidate `candidate` (index into TpSpec::candidates).
struct BehaviourSegment {
  double from_s = 0.0;
  std::size_t candidate = 0;
};

/// How every TP tracks the candidate it follows: a_s = −k_v (v_s − v_cand),
/// a_d = −k_d d − k_dd v_d in the candidate path's Frenet frame (docs/maths.md §5's K).
struct TpModelSpec {
  double speed_gain_per_s = 0.55;
  double lateral_gain_per_s2 = 0.63;
  double lateral_damping_per_s = 1.15;
};

/// A recorded state of a TP (an imported trajectory), in the scenario frame.
struct RecordedState {
  double t_s = 0.0;
  Vec2 position_m;
  Vec2 velocity_mps;
  double heading_rad = 0.0;
};

/// Optional yielding of a TP to the EV (docs/scenarios.md, "Reacting traffic"): Treiber's
/// Intelligent Driver Model along the followed candidate's path, with the EV as the vehicle ahead while
/// the EV's footprint is in the TP's path ahead of it, and the followed candidate's speed as the
/// desired speed v0:
///   a = a_max [1 − (v/v0)^δ − (s*/s)²],  s* = s0 + max(0, v T_gap + v Δv / (2 √(a_max b))),
/// s the bumper gap to the EV along the path, Δv = v − v_EV (the EV's velocity along the path);
/// without one the last term is absent (free road). The result is clipped at −max_decel.
/// The defaults are typical IDM values for city traffic (Treiber & Kesting, "Traffic Flow
/// Dynamics", 2013) with a firm emergency braking limit; docs/scenarios.md gives the reasons.
struct YieldSpec {
  double time_gap_s = 1.0;            ///< T_gap, >= 0
  double min_gap_m = 2.0;             ///< s0, >= 0: bumper gap kept at standstill
  double max_accel_mps2 = 1.0;        ///< a_max, > 0
  double comfort_decel_mps2 = 1.5;    ///< b, > 0
  double exponent = 4.0;              ///< δ, > 0
  double max_decel_mps2 = 8.0;        ///< physical braking limit, > 0
  /// Lateral margin (m, >= 0) added to the half-widths when deciding whether the EV is in the
  /// TP's path.
  double lateral_margin_m = 0.5;
};

struct TpSpec {
  std::string id;
  TpType type = TpType::vehicle;
  double length_m = 5.0;
  double width_m = 2.0;
  /// Initial position; the TP starts on the path of its first behaviour segment's candidate,
  /// moving along it at `initial_speed_mps` (the position is projected onto that path).
  Vec2 initial_position;
  double initial_speed_mps = 0.0;
  std::vector<CandidateSpec> candidates;  ///< 1..16, unique names
  std::vector<BehaviourSegment> behaviour;  ///< first at from_s = 0, strictly increasing times
  /// Std of the white acceleration noise (m/s²) along / across the followed path, per step.
  double noise_along_mps2 = 0.0;
  double noise_across_mps2 = 0.0;
  /// Replayed behaviour (imported recordings), by increasing t_s from 0: when not empty the TP
  /// moves through these states (linear interpolation, constant velocity after the last one) and
  /// `behaviour` and the motion noise are not used.
  std::vector<RecordedState> recorded;
  /// Yields to the EV (IDM) when set; absent: follows its behaviour whatever the EV does.
  std::optional<YieldSpec> yield_to_ev;
};

/// Noise of the observation of a TP's state that the planner sees (the truth is kept for metrics).
struct ObservationSpec {
  double position_std_m = 0.0;
  double velocity_std_mps = 0.0;
};

/// One keyframe of a scripted belief profile: masses of the singleton candidates and the
/// uncertainty μ = m(Θ); Σ masses + μ = 1 (within 1e-6). Between keyframes the profile is
/// interpolated linearly; after the last one it is held.
struct Keyframe {
  double t_s = 0.0;
  std::vector<double> masses;  ///< candidate order of the TP
  double uncertainty = 0.0;
};

struct BeliefProfile {
  std::size_t tp = 0;  ///< index into Scenario::tps
  std::vector<Keyframe> keyframes;  ///< first at t_s = 0, strictly increasing
};

enum class EvidenceKind { scripted, measurement };
const char* to_string(EvidenceKind kind);

struct EvidenceSource {
  std::string name;
  EvidenceKind kind = EvidenceKind::scripted;
  // scripted: the profile per TP, corrupted by N(0, mass_noise_std²) on every mass, then clipped
  // at 0 and renormalised.
  double mass_noise_std = 0.0;
  std::vector<BeliefProfile> profiles;
  // measurement: each TP in `tps` is measured with N(0, position_noise_std_m²) per axis; the
  // likelihood of candidate j uses the measured position's offset from candidate j's path.
  std::vector<std::size_t> tps;
  double position_noise_std_m = 0.0;
  double likelihood_std_m = 1.0;
  /// Shafer discount rate (1 − reliability) applied to this source's opinions, in [0, 1].
  double discount_rate = 0.0;
  double perturbation_gain = 0.02;
  int perturbation_window_steps = 10;
};

struct FusionSpec {
  /// Weighted-belief-fusion time update of the previous estimate with the fused evidence
  /// (docs/maths.md §2 step 5). Off for scripted profiles, which already are the estimate over time.
  bool time_update = false;
};

/// Method tuning (paper §IV; γ, α not given there).
struct MethodSpec {
  double beta_most_likely = 0.85;
  double beta_all = 0.85;
  double gamma = 0.5;
  double alpha = 0.2;
};

enum class SizeLaw { confidence_region, linearized_gaussian };
const char* to_string(SizeLaw law);
Result<SizeLaw> parse_size_law(const std::string& name);

struct PlannerSpec {
  SizeLaw size_law = SizeLaw::confidence_region;
  /// Factor on the footprint ellipse's semi-axes (√2 encloses the collision rectangle).
  double footprint_factor = 1.41421356;
  /// β cap below 1 (β → 1 is infeasible).
  double beta_cap = 0.99;
  /// Horizon N (steps of SimulationSpec::step_s).
  int horizon_steps = 8;
  /// Plan choice in degraded steps (docs/planner.md "Degraded steps").
  planner::DegradedChoice degraded_choice = planner::PlannerConfig{}.degraded_choice;
  /// Ipopt's linear solver (planner::PlannerConfig::linear_solver).
  planner::LinearSolver linear_solver = planner::PlannerConfig{}.linear_solver;
};

/// A goal region of the EV (an imported planning problem): reached at a step whose time lies in
/// `time_s` with the EV's centre inside one of the polygons or circles (anywhere if there are
/// none) and its speed and heading in the optional intervals. Scenario frame.
struct GoalRegion {
  struct Circle {
    Vec2 centre_m;
    double radius_m = 0.0;
  };
  Bounds time_s;
  std::vector<std::vector<Vec2>> polygons;
  std::vector<Circle> circles;
  std::optional<Bounds> speed_mps;
  std::optional<Bounds> heading_rad;
};

/// A further ego vehicle of a scenario with several (docs/scenarios.md "Several ego vehicles"):
/// planned by its own pipeline, a TP for every other EV. `id` is unique among the EVs and TPs.
struct OtherEgo {
  std::string id;
  EgoSpec spec;
};

/// The EVs beyond `Scenario::ego`, and what each EV states about following the plan it publishes:
/// `plan_uncertainty` (μ of the "plan"/"deviates" opinion) when its plan met every constraint
/// (planner status optimal or degraded_acceptable); a plan of a degraded step states μ = 1.
struct OtherEgosSpec {
  double plan_uncertainty = 0.1;
  std::vector<OtherEgo> vehicles;
};

/// The id of Scenario::ego when a scenario declares several EVs.
inline constexpr const char* kFirstEgoId = "ev0";

struct Scenario {
  std::string name;
  std::string description;
  std::string source_file;
  std::uint64_t seed = 1;
  SimulationSpec simulation;
  RoadSpec road;
  EgoSpec ego;
  TpModelSpec tp_model;
  ObservationSpec observation;
  std::vector<TpSpec> tps;
  std::vector<EvidenceSource> evidence;
  FusionSpec fusion;
  MethodSpec method;
  PlannerSpec planner;
  /// The EV's goal (imported planning problems): reached when any one region is; empty = no goal.
  std::vector<GoalRegion> goals;
  /// Further EVs (optional key `other_egos`); empty: the single-EV scenario of the paper.
  OtherEgosSpec other_egos;
};

/// Reads and validates a scenario file: a CommonRoad XML file when the name ends in ".xml"
/// (commonroad_import.hpp, docs/commonroad.md), else the YAML format. Errors (all collected, one per line, each
/// "FILE:LINE: key.path: message"): file unreadable; malformed YAML (with the parser's line);
/// a missing key; an unknown key; a duplicate key; a wrong type (e.g. a string where a number
/// is expected); an out-of-range value (names the value and the range); cross-references
/// (unknown lane, candidate, TP), unsorted keyframes / behaviour segments, masses not summing to 1,
/// a TP without any evidence source.
Result<Scenario> load_scenario(const std::string& path);

/// As load_scenario, from text; `file_name` is used in the messages.
Result<Scenario> parse_scenario(const std::string& yaml_text, const std::string& file_name);

}  // namespace bftsmpc::scenario
