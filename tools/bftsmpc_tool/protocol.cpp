#include "protocol.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <vector>

#include "bftsmpc/belief/belief.hpp"

namespace bftsmpc::tool {

using json = nlohmann::ordered_json;  // keys in insertion order: "ok" first
namespace bf = bftsmpc::belief;

namespace {

// A bad request: its message becomes the "error" of the response.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <typename T>
T need(Result<T> r) {
  if (!r) throw RequestError(r.error().message);
  return std::move(r).value();
}

std::string short_dump(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

const json& field(const json& req, const char* key) {
  auto it = req.find(key);
  if (it == req.end()) throw RequestError(std::string("missing key '") + key + "'");
  return *it;
}

double number(const json& req, const char* key) {
  const json& v = field(req, key);
  if (!v.is_number()) throw RequestError(std::string("'") + key + "' must be a number, got " + short_dump(v));
  return v.get<double>();
}

double number_or(const json& req, const char* key, double fallback) {
  return req.contains(key) ? number(req, key) : fallback;
}

std::string string_field(const json& req, const char* key) {
  const json& v = field(req, key);
  if (!v.is_string()) throw RequestError(std::string("'") + key + "' must be a string, got " + short_dump(v));
  return v.get<std::string>();
}

std::vector<std::string> string_list(const json& v, const std::string& what) {
  if (!v.is_array()) throw RequestError(what + " must be an array of candidate names, got " + short_dump(v));
  std::vector<std::string> out;
  for (const auto& x : v) {
    if (!x.is_string()) throw RequestError(what + " must contain only strings, got " + short_dump(x));
    out.push_back(x.get<std::string>());
  }
  return out;
}

void only_keys(const json& req, std::initializer_list<const char*> allowed) {
  for (const auto& [k, v] : req.items()) {
    bool ok = k == "op" || k == "id";
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) {
      std::string valid = "op, id";
      for (const char* a : allowed) valid += std::string(", ") + a;
      throw RequestError("unknown key '" + k + "' for op '" + req.at("op").get<std::string>() +
                         "' (valid: " + valid + ")");
    }
  }
}

bf::Frame frame_of(const json& req) {
  return need(bf::Frame::create(string_list(field(req, "frame"), "'frame'")));
}

bf::MassFunction masses_of(const bf::Frame& frame, const json& list, const std::string& what) {
  if (!list.is_array())
    throw RequestError(what + " must be an array of {\"set\":[...],\"m\":x}, got " + short_dump(list));
  std::vector<bf::FocalEntry> entries;
  for (size_t i = 0; i < list.size(); ++i) {
    const json& e = list[i];
    const std::string where = what + "[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("set") || !e.contains("m")) {
      throw RequestError(where + " must be {\"set\":[...],\"m\":x}, got " + short_dump(e));
    }
    for (const auto& [k, v] : e.items()) {
      if (k != "set" && k != "m") throw RequestError(where + ": unknown key '" + k + "' (valid: set, m)");
    }
    if (!e.at("m").is_number())
      throw RequestError(where + ".m must be a number, got " + short_dump(e.at("m")));
    auto set = frame.set_of(string_list(e.at("set"), where + ".set"));
    if (!set) throw RequestError(where + ".set: " + set.error().message);
    const double mass = e.at("m").get<double>();
    // Checked here too so that the message names the set by its candidates, not by bit index.
    if (!std::isfinite(mass) || mass < 0) {
      throw RequestError(where + ": mass " + short_dump(e.at("m")) + " of set " + short_dump(e.at("set")) +
                         (std::isfinite(mass) ? " is negative" : " is not finite"));
    }
    if (*set == bf::kEmptySet && mass > 0) {
      throw RequestError(where + ": mass " + short_dump(e.at("m")) +
                         " on the empty set (closed world: m(empty) must be 0)");
    }
    entries.push_back({*set, mass});
  }
  auto m = bf::MassFunction::create(frame.size(), std::move(entries));
  if (!m) throw RequestError(what + ": " + m.error().message);
  return std::move(m).value();
}

class Formatter {
 public:
  explicit Formatter(int precision) : precision_(precision) {}
  // Rounds to `precision` significant digits so that e.g. 0.6000000000000001 prints as 0.6.
  double operator()(double x) const {
    if (!std::isfinite(x) || x == 0.0) return x == 0.0 ? 0.0 : x;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", precision_, x);
    return std::strtod(buf, nullptr);
  }
  json vec(const std::vector<double>& v) const {
    json a = json::array();
    for (double x : v) a.push_back((*this)(x));
    return a;
  }
  json masses(const bf::Frame& frame, const bf::MassFunction& m) const {
    json a = json::array();
    for (const auto& e : m.focal()) a.push_back({{"set", frame.names_of(e.set)}, {"m", (*this)(e.mass)}});
    return a;
  }

 private:
  int precision_;
};

json op_transform(const json& req, const Formatter& f) {
  only_keys(req, {"method", "frame", "masses"});
  auto method = need(bf::parse_transform_method(string_field(req, "method")));
  auto frame = frame_of(req);
  auto m = masses_of(frame, field(req, "masses"), "'masses'");
  return {{"ok", true}, {"p", f.vec(need(bf::transform(m, method)))}};
}

json op_bel_pl(const json& req, const Formatter& f, const std::string& op) {
  only_keys(req, {"frame", "masses", "set"});
  auto frame = frame_of(req);
  auto m = masses_of(frame, field(req, "masses"), "'masses'");
  auto set = frame.set_of(string_list(field(req, "set"), "'set'"));
  if (!set) throw RequestError("'set': " + set.error().message);
  const double v = op == "bel"  ? bf::belief(m, *set)
                   : op == "pl" ? bf::plausibility(m, *set)
                                : bf::commonality(m, *set);
  return {{"ok", true}, {"value", f(v)}};
}

json op_combine(const json& req, const Formatter& f) {
  only_keys(req, {"rule", "frame", "inputs"});
  auto rule = need(bf::parse_combination_rule(string_field(req, "rule")));
  auto frame = frame_of(req);
  const json& ins = field(req, "inputs");
  if (!ins.is_array() || ins.empty())
    throw RequestError("'inputs' must be a non-empty array of mass lists, got " + short_dump(ins));
  std::vector<bf::MassFunction> ms;
  for (size_t i = 0; i < ins.size(); ++i)
    ms.push_back(masses_of(frame, ins[i], "'inputs'[" + std::to_string(i) + "]"));
  auto c = need(bf::combine(ms, rule));
  return {{"ok", true}, {"masses", f.masses(frame, c.masses)}, {"conflict", f(c.conflict)}};
}

json op_discount(const json& req, const Formatter& f) {
  only_keys(req, {"rate", "frame", "masses"});
  const double rate = number(req, "rate");
  auto frame = frame_of(req);
  auto m = masses_of(frame, field(req, "masses"), "'masses'");
  return {{"ok", true}, {"masses", f.masses(frame, need(bf::discount(m, rate)))}};
}

json op_tightening(const json& req, const Formatter& f) {
  only_keys(req, {"gamma", "alpha", "mu", "pl"});
  const bf::RiskParams defaults;
  auto t = need(bf::tightening_factor(number(req, "pl"), number(req, "mu"),
                                      number_or(req, "gamma", defaults.gamma),
                                      number_or(req, "alpha", defaults.alpha)));
  if (t.ignore) return {{"ok", true}, {"ignore", true}};
  return {{"ok", true}, {"factor", f(t.factor)}};
}

json op_risk(const json& req, const Formatter& f) {
  only_keys(req, {"method", "frame", "masses", "beta", "gamma", "alpha"});
  auto method = need(bf::parse_risk_method(string_field(req, "method")));
  auto frame = frame_of(req);
  auto m = masses_of(frame, field(req, "masses"), "'masses'");
  bf::RiskParams p;
  p.beta_all = p.beta_most_likely = number_or(req, "beta", p.beta_all);
  p.gamma = number_or(req, "gamma", p.gamma);
  p.alpha = number_or(req, "alpha", p.alpha);
  auto r = need(bf::compute_risk(m, method, p));
  json beta = json::array(), scale = json::array(), active = json::array();
  for (const auto& c : r) {
    beta.push_back(f(c.beta));
    scale.push_back(f(c.scale));
    active.push_back(c.active);
  }
  return {{"ok", true}, {"beta", beta}, {"scale", scale}, {"active", active}};
}

constexpr const char* kOps = "transform, bel, pl, q, combine, discount, tightening, risk";

}  // namespace

std::string handle_request(std::string_view line, int line_number, const ProtocolOptions& options) {
  const Formatter f(options.precision);
  json id;
  json resp;
  try {
    json req;
    try {
      req = json::parse(line);
    } catch (const json::exception& e) {  // parse_error, or out_of_range for e.g. 1e400
      throw RequestError("line " + std::to_string(line_number) + ": malformed JSON (" + e.what() + ")");
    }
    if (!req.is_object()) throw RequestError("a request must be a JSON object, got " + short_dump(req));
    if (req.contains("id")) id = req.at("id");
    const std::string op = string_field(req, "op");
    if (op == "transform") {
      resp = op_transform(req, f);
    } else if (op == "bel" || op == "pl" || op == "q") {
      resp = op_bel_pl(req, f, op);
    } else if (op == "combine") {
      resp = op_combine(req, f);
    } else if (op == "discount") {
      resp = op_discount(req, f);
    } else if (op == "tightening") {
      resp = op_tightening(req, f);
    } else if (op == "risk") {
      resp = op_risk(req, f);
    } else {
      throw RequestError("unknown op '" + op + "' (valid: " + kOps + ")");
    }
  } catch (const RequestError& e) {
    resp = {{"ok", false}, {"error", e.what()}};
  } catch (const std::exception& e) {  // a bug, reported instead of ending the stream
    resp = {{"ok", false}, {"error", std::string("internal error: ") + e.what()}};
  }
  if (!id.is_null()) resp["id"] = id;
  return resp.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string protocol_help() {
  return R"(Protocol: JSON Lines. One request object per line on stdin; one response object per line on
stdout, in the same order. A bad line gives {"ok":false,"error":"..."} and the tool goes on.
Blank lines are skipped. Every request may carry "id" (any JSON value), echoed in the response.
Masses are lists [{"set":["keep"],"m":0.4}, ...] over "frame" (candidate names, at most 16);
they must be non-negative, sum to 1 (1e-9) and use no empty set; duplicate sets are summed.
Unknown keys are rejected. Numbers are printed with --precision significant digits.

  {"op":"transform","method":M,"frame":[...],"masses":[...]}      -> {"ok":true,"p":[...]}
      M: inverse_plausibility | normalized_singletons | pignistic | plausibility
  {"op":"bel"|"pl"|"q","frame":[...],"masses":[...],"set":[...]}  -> {"ok":true,"value":x}
  {"op":"combine","rule":R,"frame":[...],"inputs":[[masses],[masses],...]}
      R: dempster | yager | conjunctive | disjunctive | dubois_prade | cumulative | weighted
                                            -> {"ok":true,"masses":[...],"conflict":K}
      (conjunctive reports the conflict as {"set":[],"m":K}; "conflict" is K of the
       conjunctive combination of the inputs, for every rule)
  {"op":"discount","rate":r,"frame":[...],"masses":[...]}         -> {"ok":true,"masses":[...]}
      r: discount RATE in [0,1] (mass r moves to the whole frame)
  {"op":"tightening","gamma":g,"alpha":a,"mu":u,"pl":p}           -> {"ok":true,"factor":f}
      or {"ok":true,"ignore":true} when the candidate is dropped (gamma 0.5, alpha 0.2 if absent)
  {"op":"risk","method":K,"frame":[...],"masses":[...],"beta":b,"gamma":g,"alpha":a}
      K: most_likely | all | probability | inverse_plausibility | tightening
      (beta, gamma, alpha optional: 0.85, 0.5, 0.2) -> {"ok":true,"beta":[...],"scale":[...],"active":[...]}

Example:
  echo '{"op":"transform","method":"inverse_plausibility","frame":["keep","change"],"masses":[{"set":["keep"],"m":0.4},{"set":["change"],"m":0.1},{"set":["keep","change"],"m":0.5}]}' | bftsmpc-tool
  {"ok":true,"p":[0.6,0.4]}
)";
}

}  // namespace bftsmpc::tool
