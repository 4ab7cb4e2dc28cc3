// libFuzzer target: the wire codec's decoders (libs/service/codec.hpp), i.e. what a service does
// with a sample another process put on DDS. The input does not hold bytes of the wire format: it
// is a script of field edits (FuzzedDataProvider) applied to a valid message of a real run
// (tests/services/data/two_sources.yaml: one scripted and one measurement source, two TPs), so
// the fuzzer explores values near the valid ones as well as far from them.
//   byte 0        which decoder (run spec, evidence, candidates, opinion, risk, ego, command) and
//                 which base sample (of the TPs/sources)
//   then per field, in declaration order: keep it, or replace it (special doubles, extreme
//   integers, a random string; sequences cleared, resized, grown or shrunk)
// Properties: no crash, no exception, no undefined behaviour; a decoded run spec encodes and
// decodes again; every rejection is a message naming the topic.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

#include "bftsmpc/belief/risk.hpp"
#include "bftsmpc/scenario/scenario.hpp"
#include "bftsmpc/scenario/runner.hpp"
#include "bftsmpc/scenario/world.hpp"
#include "bftsmpc/service/codec.hpp"

using namespace bftsmpc;

namespace {

// --- Field edits

struct Edit {
  FuzzedDataProvider& f;

  bool touch() { return f.ConsumeBool(); }

  void operator()(double& x) {
    if (!touch()) return;
    constexpr double inf = std::numeric_limits<double>::infinity();
    switch (f.ConsumeIntegralInRange<int>(0, 9)) {
      case 0: x = std::numeric_limits<double>::quiet_NaN(); break;
      case 1: x = inf; break;
      case 2: x = -inf; break;
      case 3: x = 0.0; break;
      case 4: x = -x; break;
      case 5: x = std::numeric_limits<double>::max(); break;
      case 6: x = std::numeric_limits<double>::denorm_min(); break;
      case 7: x = x * f.ConsumeFloatingPointInRange<double>(-4.0, 4.0); break;
      case 8: x = f.ConsumeProbability<double>(); break;
      default: x = f.ConsumeFloatingPoint<double>(); break;
    }
  }
  template <class I>
  void integer(I& x) {
    if (!touch()) return;
    switch (f.ConsumeIntegralInRange<int>(0, 5)) {
      case 0: x = 0; break;
      case 1: x = std::numeric_limits<I>::min(); break;
      case 2: x = std::numeric_limits<I>::max(); break;
      case 3: x = static_cast<I>(x + 1); break;
      case 4: x = static_cast<I>(x - 1); break;
      default: x = f.ConsumeIntegral<I>(); break;
    }
  }
  void operator()(int32_t& x) { integer(x); }
  void operator()(uint32_t& x) { integer(x); }
  void operator()(int64_t& x) { integer(x); }
  void operator()(uint64_t& x) { integer(x); }
  void operator()(bool& x) {
    if (touch()) x = !x;
  }
  void operator()(std::string& s) {
    if (touch()) s = f.ConsumeRandomLengthString(40);
  }
  template <std::size_t N>
  void operator()(std::array<double, N>& a) {
    for (auto& x : a) (*this)(x);
  }
  template <class T>
  void operator()(std::vector<T>& v) {
    if (touch()) {
      switch (f.ConsumeIntegralInRange<int>(0, 3)) {
        case 0: v.clear(); break;
        case 1: v.resize(f.ConsumeIntegralInRange<std::size_t>(0, 40)); break;
        case 2: if (!v.empty()) v.push_back(v.back()); break;
        default: if (!v.empty()) v.pop_back(); break;
      }
    }
    for (auto& x : v) visit(x, *this);
  }
};

// The fields of each decoded message, in the order of idl/bftsmpc_wire.idl.
template <class T, class V>
void visit(T& x, V& v) { v(x); }  // scalars and strings
template <class V>
void visit(msg::FocalMass& m, V& v) { v(m.set_mask); v(m.mass); }
template <class V>
void visit(msg::TrajectoryPoint& p, V& v) { v(p.t_s); v(p.x_m); v(p.y_m); v(p.vx_mps); v(p.vy_mps); v(p.position_cov_m2); }
template <class V>
void visit(msg::Candidate& c, V& v) { v(c.candidate_index); v(c.label); v(c.points); }
template <class V>
void visit(msg::CandidateRisk& c, V& v) { v(c.candidate_index); v(c.beta); v(c.ellipse_scale); v(c.active); }
template <class V>
void visit(msg::PlannedState& s, V& v) {
  v(s.t_s); v(s.x_m); v(s.vx_mps); v(s.y_m); v(s.vy_mps); v(s.ax_mps2); v(s.ay_mps2);
}
template <class V>
void visit(msg::RunSpecTp& t, V& v) { v(t.name); v(t.tp_kind); v(t.length_m); v(t.width_m); v(t.candidate_labels); }
template <class V>
void visit(msg::RunSpecSource& s, V& v) {
  v(s.name); v(s.kind); v(s.tp_ids); v(s.likelihood_std_m); v(s.discount_rate); v(s.perturbation_gain);
  v(s.perturbation_window_steps);
}
template <class V>
void visit(msg::RunSpecPlanner& p, V& v) {
  v(p.sample_time_s); v(p.horizon_steps); v(p.q_diag); v(p.p_diag); v(p.r_diag); v(p.s_diag); v(p.v_ref_mps);
  v(p.lane_centre_y_m); v(p.lane_centres_m); v(p.y_min_m); v(p.y_max_m); v(p.vx_min_mps); v(p.vx_max_mps);
  v(p.vy_min_mps); v(p.vy_max_mps); v(p.ax_min_mps2); v(p.ax_max_mps2); v(p.ay_min_mps2); v(p.ay_max_mps2);
  v(p.ev_length_m); v(p.ev_width_m); v(p.size_law); v(p.footprint_enclosing_factor); v(p.beta_cap);
  v(p.degraded_choice); v(p.linear_solver);
}
template <class V>
void visit(msg::RunSpec& m, V& v) {
  v(m.step); v(m.run_id); v(m.scenario); v(m.mode); v(m.seed); v(m.total_steps); v(m.dt_s); v(m.tps); v(m.sources);
  v(m.fusion_time_update); v(m.method); v(m.beta_most_likely); v(m.beta_all); v(m.gamma); v(m.alpha);
  visit(m.planner, v);
}
template <class V>
void visit(msg::Evidence& m, V& v) {
  v(m.step); v(m.run_id); v(m.tp_id); v(m.source_id); v(m.frame_size); v(m.kind); v(m.focal_sets);
  v(m.candidate_offsets_m);
}
template <class V>
void visit(msg::CandidateTrajectories& m, V& v) {
  v(m.step); v(m.run_id); v(m.tp_id); v(m.tp_kind); v(m.length_m); v(m.width_m); v(m.dt_s); v(m.candidates);
}
template <class V>
void visit(msg::Opinion& m, V& v) {
  v(m.step); v(m.run_id); v(m.tp_id); v(m.frame_size); v(m.focal_sets); v(m.uncertainty); v(m.conflict); v(m.belief);
  v(m.plausibility); v(m.num_sources);
}
template <class V>
void visit(msg::RiskAssessment& m, V& v) { v(m.step); v(m.run_id); v(m.tp_id); v(m.method); v(m.candidates); }
template <class V>
void visit(msg::EgoState& m, V& v) {
  v(m.step); v(m.run_id); v(m.time_s); v(m.x_m); v(m.vx_mps); v(m.y_m); v(m.vy_mps); v(m.ax_mps2); v(m.ay_mps2);
  v(m.length_m); v(m.width_m);
}
template <class V>
void visit(msg::ControlCommand& m, V& v) {
  v(m.step); v(m.run_id); v(m.ax_mps2); v(m.ay_mps2); v(m.planned); v(m.solver_status); v(m.reason); v(m.iterations);
  v(m.solve_time_s); v(m.cost); v(m.input_step); v(m.input_source_timestamp_ns);
}

// --- Valid samples of one real run (built once)

struct Base {
  scenario::RunSpec spec;
  msg::RunSpec run_spec;
  std::vector<msg::Evidence> evidence;
  std::vector<msg::CandidateTrajectories> candidates;
  std::vector<msg::Opinion> opinions;
  std::vector<msg::RiskAssessment> risks;
  msg::EgoState ego;
  msg::ControlCommand command;
};

Base make_base() {
  const std::string path = std::string(BFTSMPC_SOURCE_DIR) + "/tests/services/data/two_sources.yaml";
  auto sc = scenario::load_scenario(path);
  if (!sc) {
    std::fprintf(stderr, "fuzz_codec: %s\n", sc.error().message.c_str());
    std::abort();
  }
  Base b;
  b.spec = scenario::make_run_spec(sc.value(), belief::RiskMethod::inverse_plausibility, sc->planner.size_law, sc->seed,
                                   scenario::RunMode::lockstep, 7);
  b.run_spec = service::encode_run_spec(b.spec);
  scenario::World world(sc.value(), 2, scenario::cost_weights(sc.value()));
  const scenario::Observation obs = world.observe();
  for (const auto& e : obs.evidence) b.evidence.push_back(service::encode_evidence(e, 7, 0));
  for (const auto& tp : obs.tps) b.candidates.push_back(service::encode_candidates(tp, b.spec, 0));
  auto op = belief::MassFunction::create(2, {{1u, 0.5}, {2u, 0.2}, {3u, 0.3}}).value();
  for (int tp = 0; tp < static_cast<int>(b.spec.tps.size()); ++tp) {
    b.opinions.push_back(service::encode_opinion({op, 0.0, 1}, 7, 0, tp));
    auto risk = belief::compute_risk(op, belief::RiskMethod::inverse_plausibility).value();
    b.risks.push_back(service::encode_risk(risk, belief::RiskMethod::inverse_plausibility, 7, 0, tp));
  }
  b.ego = service::encode_ego(world.ego(), scenario::Command{}, b.spec, 0, 0.0);
  planner::PlanResult plan;
  plan.states.assign(3, planner::EgoState{});
  plan.inputs.assign(2, Eigen::Vector2d::Zero());
  plan.status = planner::PlanStatus::optimal;
  b.command = service::encode_command(plan, 7, 0, 0, 0, 0.2);
  return b;
}

const Base& base() {
  static const Base b = make_base();
  return b;
}

template <class M, class R>
void expect_named(const R& r, const M&, const char* topic) {
  if (!r && r.error().message.empty()) {
    std::fprintf(stderr, "%s: a rejection with an empty message\n", topic);
    std::abort();
  }
}

template <class T>
const T& pick(const std::vector<T>& v, uint8_t k) {
  return v[k % v.size()];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const Base& b = base();
  const uint8_t which = data[0], k = data[1];
  FuzzedDataProvider f(data + 2, size - 2);
  Edit edit{f};
  switch (which % 7) {
    case 0: {
      msg::RunSpec m = b.run_spec;
      visit(m, edit);
      auto d = service::decode_run_spec(m, planner::PlannerConfig{});
      expect_named(d, m, "run spec");
      if (d) {
        auto again = service::decode_run_spec(service::encode_run_spec(d.value()), planner::PlannerConfig{});
        if (!again) {
          std::fprintf(stderr, "a decoded run spec does not decode again: %s\n", again.error().message.c_str());
          std::abort();
        }
      }
      break;
    }
    case 1: {
      msg::Evidence m = pick(b.evidence, k);
      visit(m, edit);
      expect_named(service::decode_evidence(m, b.spec), m, "evidence");
      break;
    }
    case 2: {
      msg::CandidateTrajectories m = pick(b.candidates, k);
      visit(m, edit);
      expect_named(service::decode_candidates(m, b.spec), m, "candidates");
      break;
    }
    case 3: {
      msg::Opinion m = pick(b.opinions, k);
      visit(m, edit);
      expect_named(service::decode_opinion(m, (k & 0x80) ? &b.spec : nullptr), m, "opinion");
      break;
    }
    case 4: {
      msg::RiskAssessment m = pick(b.risks, k);
      visit(m, edit);
      expect_named(service::decode_risk(m, (k & 0x80) ? &b.spec : nullptr), m, "risk");
      break;
    }
    case 5: {
      msg::EgoState m = b.ego;
      visit(m, edit);
      expect_named(service::decode_ego(m), m, "ego");
      break;
    }
    default: {
      msg::ControlCommand m = b.command;
      visit(m, edit);
      expect_named(service::decode_command(m), m, "command");
      break;
    }
  }
  return 0;
}
