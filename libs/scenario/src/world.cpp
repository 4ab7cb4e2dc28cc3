#include "bftsmpc/scenario/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/planner/prediction.hpp"
#include "bftsmpc/scenario/replay.hpp"

namespace bftsmpc::scenario {

planner::TpType to_planner(TpType t) {
  switch (t) {
    case TpType::vehicle: return planner::TpType::vehicle;
    case TpType::cyclist: return planner::TpType::cyclist;
    case TpType::pedestrian: return planner::TpType::pedestrian;
  }
  return planner::TpType::vehicle;
}

namespace {

// The TP tracking model's along-path acceleration (docs/maths.md §5's K): the speed tracks the
// candidate's speed.
double tracking_acceleration(double vs, double target_speed, const TpModelSpec& m) {
  return -m.speed_gain_per_s * (vs - target_speed);
}

// One step in a path's Frenet frame: along-path acceleration `as_model` (the tracking model's, or
// a yielding TP's IDM acceleration) plus noise; the offset converges to 0 by the tracking model.
// Exact double-integrator update with the acceleration held over the step.
void frenet_step(double& s, double& vs, double& d, double& vd, double as_model, const TpModelSpec& m, double T,
                 double noise_s, double noise_d) {
  double as = as_model + noise_s;
  double ad = -m.lateral_gain_per_s2 * d - m.lateral_damping_per_s * vd + noise_d;
  s += T * vs + 0.5 * T * T * as;
  vs += T * as;
  d += T * vd + 0.5 * T * T * ad;
  vd += T * ad;
}

OrientedRect ego_rect(const EgoState& e, const EgoSpec& spec) { return ego_footprint(e, spec); }

// A stream seed derived from the run seed and a stream id (splitmix64 of the pair), so streams
// are independent of each other and of how many numbers other streams draw.
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double gauss(std::mt19937_64& rng, double std) {
  if (std <= 0.0) return 0.0;
  // Box–Muller on our own uniform draws: std::normal_distribution's algorithm is unspecified,
  // this keeps runs identical across standard libraries.
  constexpr double two_pi = 6.283185307179586;
  double u1 = (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  double u2 = (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  return std * std::sqrt(-2.0 * std::log(u1)) * std::cos(two_pi * u2);
}

}  // namespace

OrientedRect ego_footprint(const EgoState& e, const EgoSpec& spec) {
  // Heading from the velocity; frozen (0) when the EV (nearly) stands.
  OrientedRect r{{e.x_m, e.y_m}, std::atan2(e.vy_mps, std::max(e.vx_mps, 1e-3)), spec.length_m, spec.width_m};
  if (std::abs(e.vx_mps) < 0.1 && std::abs(e.vy_mps) < 0.1) r.heading_rad = 0.0;
  return r;
}

double idm_acceleration(const YieldSpec& p, double v, double v0, const std::optional<IdmAhead>& ahead) {
  BFTSMPC_CHECK(v0 > 0.0 && std::isfinite(v0), "desired speed " << v0);
  BFTSMPC_CHECK(std::isfinite(v) && v >= 0.0, "speed " << v);
  double a = p.max_accel_mps2 * (1.0 - std::pow(v / v0, p.exponent));
  if (ahead) {
    if (!(ahead->gap_m > 0.0)) return -p.max_decel_mps2;
    const double s_star = p.min_gap_m + std::max(0.0, v * p.time_gap_s + v * (v - ahead->ahead_speed_mps) /
                                                                           (2.0 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2)));
    const double r = s_star / ahead->gap_m;
    a -= p.max_accel_mps2 * r * r;
  }
  return std::clamp(a, -p.max_decel_mps2, p.max_accel_mps2);
}

std::optional<IdmAhead> ev_ahead_in_path(const Path& path, double tp_s, double tp_length_m, double tp_width_m,
                                      const OrientedRect& ev, Vec2 ev_velocity, double lateral_margin_m) {
  const FrenetPoint f = path.project(ev.centre);
  if (f.s_m <= tp_s) return std::nullopt;  // the EV is behind: not ahead
  const Vec2 e{std::cos(ev.heading_rad), std::sin(ev.heading_rad)};
  const double c = std::abs(dot(e, f.tangent)), sn = std::abs(dot(e, f.normal));
  const double half_along = 0.5 * (ev.length_m * c + ev.width_m * sn);
  const double half_across = 0.5 * (ev.length_m * sn + ev.width_m * c);
  if (std::abs(f.d_m) >= half_across + 0.5 * tp_width_m + lateral_margin_m) return std::nullopt;
  return IdmAhead{f.s_m - half_along - (tp_s + 0.5 * tp_length_m), dot(ev_velocity, f.tangent)};
}

EgoState ego_dynamics(const EgoState& s, const Command& u, double T) {
  EgoState n;
  n.x_m = s.x_m + T * s.vx_mps + 0.5 * T * T * u.ax_mps2;
  n.vx_mps = s.vx_mps + T * u.ax_mps2;
  n.y_m = s.y_m + T * s.vy_mps + 0.5 * T * T * u.ay_mps2;
  n.vy_mps = s.vy_mps + T * u.ay_mps2;
  return n;
}

namespace {

planner::CandidatePrediction predict_one(const CandidateSpec& candidate, const Path& path, TpType type,
                                         const TpModelSpec& model, Vec2 position_m, Vec2 velocity_mps,
                                         double progress_s, double T, int steps) {
  FrenetPoint f = path.project(position_m);
  double s = f.s_m, vs = 0, d = 0, vd = 0;
  if (candidate.anchor == Anchor::progress) {
    s = progress_s;
    vs = norm(velocity_mps);
  } else if (candidate.anchor == Anchor::path) {
    // On the path, moving along it at the measured speed (a keep-lane candidate stays on the lane
    // centre however the TP drifts).
    vs = norm(velocity_mps);
  } else {
    d = f.d_m;
    vs = dot(velocity_mps, f.tangent);
    vd = dot(velocity_mps, f.normal);
  }
  planner::NoiseModel noise = planner::default_noise_model(to_planner(type));
  Eigen::Matrix<double, 2, 4> K;
  K << 0, -model.speed_gain_per_s, 0, 0, 0, 0, -model.lateral_gain_per_s2, -model.lateral_damping_per_s;
  // Covariance in Frenet coordinates [s, v_s, d, v_d], rotated into the world at each predicted point.
  std::vector<Eigen::Matrix4d> cov = planner::propagate_covariance(noise.sigma_0, noise, K, T, steps);
  planner::CandidatePrediction out;
  out.positions_m.reserve(static_cast<std::size_t>(steps));
  out.position_covariance_m2.reserve(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    frenet_step(s, vs, d, vd, tracking_acceleration(vs, candidate.speed_mps, model), model, T, 0.0, 0.0);
    Vec2 p = path.to_world(s, d);
    Vec2 t = path.tangent_at(s);
    Eigen::Matrix2d R;
    R << t.x, -t.y, t.y, t.x;
    Eigen::Matrix2d c;
    c << cov[k](0, 0), cov[k](0, 2), cov[k](2, 0), cov[k](2, 2);
    out.positions_m.emplace_back(p.x, p.y);
    out.position_covariance_m2.push_back(R * c * R.transpose());
  }
  return out;
}

}  // namespace

std::vector<planner::CandidatePrediction> predict_candidates(const TpSpec& tp, const std::vector<Path>& paths,
                                                             const TpModelSpec& model, Vec2 position_m,
                                                             Vec2 velocity_mps, double T, int steps) {
  BFTSMPC_CHECK(paths.size() == tp.candidates.size(), paths.size() << " paths for " << tp.candidates.size() << " candidates");
  // Progress = arc length along the best-matching candidate path (smallest |offset|).
  double progress = 0.0, best = std::numeric_limits<double>::infinity();
  for (const Path& p : paths) {
    FrenetPoint f = p.project(position_m);
    if (std::abs(f.d_m) < best) {
      best = std::abs(f.d_m);
      progress = f.s_m;
    }
  }
  std::vector<planner::CandidatePrediction> out;
  for (std::size_t c = 0; c < paths.size(); ++c)
    out.push_back(predict_one(tp.candidates[c], paths[c], tp.type, model, position_m, velocity_mps, progress, T, steps));
  return out;
}

World::World(const Scenario& scenario, std::uint64_t seed, const CostWeights& weights)
    : scenario_(scenario),
      ego_(scenario.ego.initial),
      motion_rng_(stream_seed(seed, 0)),
      observation_rng_(stream_seed(seed, 1)),
      weights_(weights) {
  for (std::size_t i = 0; i < scenario_.evidence.size(); ++i) evidence_rng_.emplace_back(stream_seed(seed, 100 + i));
  paths_.resize(scenario_.tps.size());
  tps_.resize(scenario_.tps.size());
  motion_.resize(scenario_.tps.size());
  for (std::size_t t = 0; t < scenario_.tps.size(); ++t) {
    const TpSpec& spec = scenario_.tps[t];
    for (const auto& c : spec.candidates) paths_[t].emplace_back(c.path);
    std::size_t c0 = spec.behaviour.front().candidate;
    FrenetPoint f = paths_[t][c0].project(spec.initial_position);
    motion_[t] = {c0, f.s_m, spec.initial_speed_mps, 0.0, 0.0};
    if (spec.recorded.empty()) update_truth(t);
    else replay_truth(t, 0.0);
  }
  metrics_.start(ego_);
}

void World::update_truth(std::size_t t) {
  const TpMotion& m = motion_[t];
  const Path& path = paths_[t][m.candidate];
  Vec2 tan = path.tangent_at(m.s);
  Vec2 nrm{-tan.y, tan.x};
  TpTruth& tr = tps_[t];
  tr.position_m = path.to_world(m.s, m.d);
  tr.velocity_mps = m.vs * tan + m.vd * nrm;
  tr.followed_candidate = m.candidate;
  // Heading from the velocity; a (nearly) standing TP keeps the path's direction.
  tr.heading_rad = norm(tr.velocity_mps) > 0.1 ? std::atan2(tr.velocity_mps.y, tr.velocity_mps.x)
                                               : std::atan2(tan.y, tan.x);
}

void World::replay_truth(std::size_t t, double time_s) {
  RecordedState r = replay_at(scenario_.tps[t].recorded, time_s);
  tps_[t] = {r.position_m, r.velocity_mps, r.heading_rad, nearest_candidate(paths_[t], r.position_m)};
}

void World::switch_to(std::size_t t, std::size_t candidate) {
  // Re-express the true state in the new candidate path's Frenet frame: the TP does not jump.
  const TpTruth& tr = tps_[t];
  FrenetPoint f = paths_[t][candidate].project(tr.position_m);
  motion_[t] = {candidate, f.s_m, dot(tr.velocity_mps, f.tangent), f.d_m, dot(tr.velocity_mps, f.normal)};
}

double World::yield_acceleration(std::size_t t, const EgoState& ev) const {
  const TpSpec& spec = scenario_.tps[t];
  const TpMotion& m = motion_[t];
  const auto ahead = ev_ahead_in_path(paths_[t][m.candidate], m.s, spec.length_m, spec.width_m,
                                   ego_rect(ev, scenario_.ego), {ev.vx_mps, ev.vy_mps}, spec.yield_to_ev->lateral_margin_m);
  return idm_acceleration(*spec.yield_to_ev, std::max(0.0, m.vs), spec.candidates[m.candidate].speed_mps, ahead);
}

Observation World::observe() {
  Observation obs;
  obs.step = step_;
  obs.time_s = time_s();
  obs.ego = ego_;
  obs.last_applied = last_u_;
  const double T = scenario_.simulation.step_s;
  const int N = scenario_.planner.horizon_steps;
  for (std::size_t t = 0; t < tps_.size(); ++t) {
    const TpSpec& spec = scenario_.tps[t];
    TpObservation o;
    o.tp = t;
    o.position_m = tps_[t].position_m + Vec2{gauss(observation_rng_, scenario_.observation.position_std_m),
                                             gauss(observation_rng_, scenario_.observation.position_std_m)};
    o.velocity_mps = tps_[t].velocity_mps + Vec2{gauss(observation_rng_, scenario_.observation.velocity_std_mps),
                                                 gauss(observation_rng_, scenario_.observation.velocity_std_mps)};
    o.heading_rad = norm(o.velocity_mps) > 0.5 ? std::atan2(o.velocity_mps.y, o.velocity_mps.x) : tps_[t].heading_rad;
    Vec2 ext = axis_aligned_extent({o.position_m, o.heading_rad, spec.length_m, spec.width_m});
    o.extent_x_m = ext.x;
    o.extent_y_m = ext.y;
    o.candidates = predict_candidates(spec, paths_[t], scenario_.tp_model, o.position_m, o.velocity_mps, T, N);
    obs.tps.push_back(std::move(o));
  }
  for (std::size_t si = 0; si < scenario_.evidence.size(); ++si) {
    const EvidenceSource& src = scenario_.evidence[si];
    auto& rng = evidence_rng_[si];
    if (src.kind == EvidenceKind::scripted) {
      for (const BeliefProfile& prof : src.profiles) {
        // Linear interpolation between keyframes, held after the last.
        const auto& kfs = prof.keyframes;
        std::size_t j = 0;
        while (j + 1 < kfs.size() && kfs[j + 1].t_s <= obs.time_s) ++j;
        std::vector<double> m = kfs[j].masses;
        double mu = kfs[j].uncertainty;
        if (j + 1 < kfs.size()) {
          double a = (obs.time_s - kfs[j].t_s) / (kfs[j + 1].t_s - kfs[j].t_s);
          for (std::size_t c = 0; c < m.size(); ++c) m[c] += a * (kfs[j + 1].masses[c] - m[c]);
          mu += a * (kfs[j + 1].uncertainty - mu);
        }
        // The paper's "belief assignments corrupted by significant noise": additive Gaussian on
        // every mass, clipped at 0, renormalised to 1.
        double sum = 0.0;
        for (double& v : m) {
          v = std::max(0.0, v + gauss(rng, src.mass_noise_std));
          sum += v;
        }
        mu = std::max(0.0, mu + gauss(rng, src.mass_noise_std));
        sum += mu;
        if (sum <= 1e-12) {
          std::fill(m.begin(), m.end(), 0.0);
          mu = 1.0;
        } else {
          for (double& v : m) v /= sum;
          mu /= sum;
        }
        EvidenceSample e;
        e.source = si;
        e.tp = prof.tp;
        e.kind = EvidenceKind::scripted;
        e.masses = std::move(m);
        e.uncertainty = mu;
        obs.evidence.push_back(std::move(e));
      }
    } else {
      for (std::size_t t : src.tps) {
        Vec2 z = tps_[t].position_m + Vec2{gauss(rng, src.position_noise_std_m), gauss(rng, src.position_noise_std_m)};
        EvidenceSample e;
        e.source = si;
        e.tp = t;
        e.kind = EvidenceKind::measurement;
        for (const Path& p : paths_[t]) e.candidate_offsets_m.push_back(p.project(z).d_m);
        obs.evidence.push_back(std::move(e));
      }
    }
  }
  return obs;
}

StepMetrics World::step(const Command& u) {
  BFTSMPC_CHECK(!done(), "step " << step_ << " of " << scenario_.simulation.steps);
  BFTSMPC_CHECK(std::isfinite(u.ax_mps2) && std::isfinite(u.ay_mps2), "u=(" << u.ax_mps2 << ", " << u.ay_mps2 << ")");
  const double T = scenario_.simulation.step_s;
  const EgoState ev_before = ego_;  // yielding TPs react to where the EV is at the start of the step
  ego_ = ego_dynamics(ego_, u, T);
  const double t_next = (step_ + 1) * T;
  for (std::size_t t = 0; t < tps_.size(); ++t) {
    const TpSpec& spec = scenario_.tps[t];
    // Motion noise is drawn for every TP every step, whatever happens, to keep the stream aligned.
    double ws = gauss(motion_rng_, spec.noise_along_mps2), wd = gauss(motion_rng_, spec.noise_across_mps2);
    if (!spec.recorded.empty()) {
      replay_truth(t, t_next);
      continue;
    }
    TpMotion& m = motion_[t];
    const double as = spec.yield_to_ev ? yield_acceleration(t, ev_before)
                                       : tracking_acceleration(m.vs, spec.candidates[m.candidate].speed_mps, scenario_.tp_model);
    frenet_step(m.s, m.vs, m.d, m.vd, as, scenario_.tp_model, T, ws, wd);
    m.vs = std::max(0.0, m.vs);  // TPs do not reverse
    update_truth(t);
    // Behaviour switches take effect from their time on.
    std::size_t want = spec.behaviour.front().candidate;
    for (const auto& seg : spec.behaviour)
      if (seg.from_s <= t_next + 1e-9) want = seg.candidate;
    if (want != m.candidate) {
      switch_to(t, want);
      update_truth(t);
    }
  }

  StepMetrics sm;
  sm.step = step_;
  sm.time_s = t_next;
  sm.stage_cost = stage_cost(weights_, ego_, u, last_u_);
  cumulative_cost_ += sm.stage_cost;
  sm.cumulative_cost = cumulative_cost_;
  sm.ev_standing = ev_standing(ego_);
  last_u_ = u;
  const auto& ev = scenario_.ego;
  const OrientedRect ev_rect = ego_rect(ego_, ev);
  for (std::size_t t = 0; t < tps_.size(); ++t) {
    const TpSpec& spec = scenario_.tps[t];
    OrientedRect r{tps_[t].position_m, tps_[t].heading_rad, spec.length_m, spec.width_m};
    Vec2 ext = axis_aligned_extent(r);
    double f = scenario_.planner.footprint_factor;
    TpStepMetrics tm;
    tm.collision = overlap(ev_rect, r);
    tm.distance_m = distance(ev_rect, r);
    tm.safety_value = safety_value({ego_.x_m, ego_.y_m}, tps_[t].position_m, f * (ev.length_m + ext.x) / 2,
                                   f * (ev.width_m + ext.y) / 2);
    sm.collision |= tm.collision;
    sm.safety_violation |= tm.safety_value < 1.0;
    sm.min_safety_value = std::min(sm.min_safety_value, tm.safety_value);
    sm.min_distance_m = std::min(sm.min_distance_m, tm.distance_m);
    sm.tps.push_back(tm);
  }
  metrics_.add(sm, ego_);
  ++step_;
  return sm;
}

}  // namespace bftsmpc::scenario
