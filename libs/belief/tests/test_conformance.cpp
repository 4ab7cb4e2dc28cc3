// Conformance: every vector of tests/data/ds_vectors.json (transcribed from pyds, R dst, THEGAME
// and go-subjectivelogic; provenance and licences in tests/data/README.md, exact definition of
// every op in tests/data/verify_ds.py) run through the library. Every op in the file must have a
// runner: a vector is never skipped, an op without a runner fails the test with its name and count.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "bftsmpc/belief/belief.hpp"

using bftsmpc::Result;
using namespace bftsmpc::belief;
using nlohmann::json;

namespace {

#ifndef BFTSMPC_DS_VECTORS
#error "BFTSMPC_DS_VECTORS must be defined by CMake (libs/belief/tests/data/ds_vectors.json)"
#endif

json load_vectors() {
  const std::filesystem::path path = BFTSMPC_DS_VECTORS;
  if (!std::filesystem::exists(path)) {
    ADD_FAILURE() << "conformance vectors not found at " << path
                  << " (libs/belief/tests/data/ds_vectors.json of the source tree, fixed at configure time)";
    return json();
  }
  std::ifstream in(path);
  return json::parse(in);
}

// A failure of one vector: thrown by the runners, collected by the test.
struct VectorFailure {
  std::string what;
};

[[noreturn]] void fail(const std::string& what) { throw VectorFailure{what}; }

template <typename T>
T need(Result<T> r, const char* what) {
  if (!r) fail(std::string(what) + " returned an error: " + r.error().message);
  return std::move(r).value();
}

struct Ctx {
  Frame frame;
  std::vector<MassFunction> inputs;
  json params;
  json expected;
  double tol;
};

MassFunction parse_masses(const Frame& frame, const json& list) {
  std::vector<FocalEntry> entries;
  for (const auto& e : list) {
    auto s = frame.set_of(e.at("set").get<std::vector<std::string>>());
    if (!s) fail("bad set in vector: " + s.error().message);
    entries.push_back({*s, e.at("m").get<double>()});
  }
  MassOptions o;
  o.allow_empty_set = true;
  o.require_unit_sum = false;  // the suites also test unnormalised inputs (normalize_sum)
  return need(MassFunction::create(frame.size(), std::move(entries), o), "MassFunction::create");
}

FocalSet query(const Ctx& c, const char* key) {
  auto s = c.frame.set_of(c.params.at(key).get<std::vector<std::string>>());
  if (!s) fail(s.error().message);
  return *s;
}

void expect_scalar(double got, double exp, double tol, const char* name = "value") {
  if (!(std::abs(got - exp) <= tol)) {
    std::ostringstream os;
    os.precision(17);
    os << name << ": got " << got << ", expected " << exp << " (tol " << tol << ")";
    fail(os.str());
  }
}

void expect_masses(const Ctx& c, const MassFunction& got) {
  MassFunction exp = parse_masses(c.frame, c.expected.at("masses"));
  std::set<FocalSet> keys;
  for (const auto& e : got.focal()) keys.insert(e.set);
  for (const auto& e : exp.focal()) keys.insert(e.set);
  for (FocalSet k : keys) {
    std::string name = "m({";
    for (const auto& n : c.frame.names_of(k)) {
      if (name.size() > 3) name += ",";
      name += n;
    }
    name += "})";
    expect_scalar(got.mass(k), exp.mass(k), c.tol, name.c_str());
  }
}

void expect_probs(const Ctx& c, const std::vector<double>& p) {
  double sum = 0;
  for (size_t i = 0; i < p.size(); ++i) sum += p[i];
  for (const auto& [name, v] : c.expected.at("probs").items()) {
    auto i = c.frame.index_of(name);
    if (!i) fail(i.error().message);
    expect_scalar(p[static_cast<size_t>(*i)], v.get<double>(), c.tol, name.c_str());
  }
  expect_scalar(sum, 1.0, 1e-12, "sum of p");
}

std::vector<double> per_atom(const Ctx& c, const json& map) {
  std::vector<double> v(static_cast<size_t>(c.frame.size()), 0.0);
  for (const auto& [name, x] : map.items()) {
    auto i = c.frame.index_of(name);
    if (!i) fail(i.error().message);
    v[static_cast<size_t>(*i)] = x.get<double>();
  }
  return v;
}

BinomialOpinion binomial(const json& o) {
  auto v = o.at("opinion").get<std::vector<double>>();
  if (v.size() != 4) fail("opinion must have 4 components");
  return {v[0], v[1], v[2], v[3]};
}

void expect_binomial(const Ctx& c, const BinomialOpinion& got) {
  auto e = c.expected.at("opinion").get<std::vector<double>>();
  expect_scalar(got.belief, e[0], c.tol, "b");
  expect_scalar(got.disbelief, e[1], c.tol, "d");
  expect_scalar(got.uncertainty, e[2], c.tol, "u");
  expect_scalar(got.base_rate, e[3], c.tol, "a");
}

using Runner = std::function<void(const Ctx&)>;

Runner combination(CombinationRule rule) {
  return [rule](const Ctx& c) { expect_masses(c, need(combine(c.inputs, rule), "combine").masses); };
}

Runner binomial_pair(Result<BinomialOpinion> (*f)(const BinomialOpinion&, const BinomialOpinion&)) {
  return [f](const Ctx& c) {
    const auto& ins = c.params.at("__raw_inputs");
    expect_binomial(c, need(f(binomial(ins.at(0)), binomial(ins.at(1))), "binomial fusion"));
  };
}

const std::map<std::string, Runner>& runners() {
  static const std::map<std::string, Runner> r = {
      {"bel",
       [](const Ctx& c) {
         expect_scalar(belief(c.inputs.at(0), query(c, "query")), c.expected.get<double>(), c.tol);
       }},
      {"pl",
       [](const Ctx& c) {
         expect_scalar(plausibility(c.inputs.at(0), query(c, "query")), c.expected.get<double>(), c.tol);
       }},
      {"q",
       [](const Ctx& c) {
         expect_scalar(commonality(c.inputs.at(0), query(c, "query")), c.expected.get<double>(), c.tol);
       }},
      {"pignistic_unnormalized_set",
       [](const Ctx& c) {
         expect_scalar(pignistic_unnormalized_set(c.inputs.at(0), query(c, "query")),
                       c.expected.get<double>(), c.tol);
       }},
      {"conjunctive", combination(CombinationRule::conjunctive)},
      {"dempster", combination(CombinationRule::dempster)},
      {"disjunctive", combination(CombinationRule::disjunctive)},
      {"yager", combination(CombinationRule::yager)},
      {"dubois_prade", combination(CombinationRule::dubois_prade)},
      {"average", [](const Ctx& c) { expect_masses(c, need(average(c.inputs), "average")); }},
      {"murphy", [](const Ctx& c) { expect_masses(c, need(murphy(c.inputs), "murphy")); }},
      {"cautious",
       [](const Ctx& c) { expect_masses(c, need(cautious(c.inputs.at(0), c.inputs.at(1)), "cautious")); }},
      {"condition",
       [](const Ctx& c) {
         expect_masses(
             c, need(condition(c.inputs.at(0), query(c, "given"), c.params.at("normalize").get<bool>()),
                     "condition"));
       }},
      {"conflict_log",
       [](const Ctx& c) {
         auto k = need(conjunctive(c.inputs), "conjunctive");
         expect_scalar(-std::log(k.masses.total() - k.masses.empty_mass()), c.expected.get<double>(), c.tol);
       }},
      {"normalize_dempster",
       [](const Ctx& c) {
         expect_masses(c, need(normalize_dempster(c.inputs.at(0)), "normalize_dempster"));
       }},
      {"normalize_sum",
       [](const Ctx& c) { expect_masses(c, need(normalize_sum(c.inputs.at(0)), "normalize_sum")); }},
      {"discount",
       [](const Ctx& c) {
         expect_masses(c, need(discount(c.inputs.at(0), c.params.at("alpha").get<double>()), "discount"));
       }},
      {"weaken",
       [](const Ctx& c) {
         expect_masses(c, need(weaken(c.inputs.at(0), c.params.at("alpha").get<double>()), "weaken"));
       }},
      {"specificity",
       [](const Ctx& c) { expect_scalar(specificity(c.inputs.at(0)), c.expected.get<double>(), c.tol); }},
      {"nonspecificity",
       [](const Ctx& c) { expect_scalar(nonspecificity(c.inputs.at(0)), c.expected.get<double>(), c.tol); }},
      {"discrepancy",
       [](const Ctx& c) { expect_scalar(discrepancy(c.inputs.at(0)), c.expected.get<double>(), c.tol); }},
      {"jousselme_distance",
       [](const Ctx& c) {
         expect_scalar(need(jousselme_distance(c.inputs.at(0), c.inputs.at(1)), "jousselme"),
                       c.expected.get<double>(), c.tol);
       }},
      {"bca_norm",
       [](const Ctx& c) {
         expect_scalar(
             need(mass_norm(c.inputs.at(0), c.inputs.at(1), c.params.at("p").get<double>()), "mass_norm"),
             c.expected.get<double>(), c.tol);
       }},
      {"belplau_row",
       [](const Ctx& c) {
         const auto& m = c.inputs.at(0);
         const FocalSet a = query(c, "query");
         const double b = belief(m, a), p = plausibility(m, a);
         const double rplau = 1 - b > 0 ? p / (1 - b) : std::numeric_limits<double>::infinity();
         const std::map<std::string, double> got = {{"bel", b},
                                                    {"disbel", belief(m, m.frame() & ~a)},
                                                    {"unc", p - b},
                                                    {"plau", p},
                                                    {"rplau", rplau}};
         for (const auto& [k, e] : c.expected.items())
           expect_scalar(got.at(k), e.get<double>(), c.tol, k.c_str());
       }},
      {"pignistic", [](const Ctx& c) { expect_probs(c, need(pignistic(c.inputs.at(0)), "pignistic")); }},
      {"plausibility_transform",
       [](const Ctx& c) {
         expect_probs(c, need(plausibility_transform(c.inputs.at(0)), "plausibility_transform"));
       }},
      {"weight_function",
       [](const Ctx& c) {
         auto w = need(weight_function(c.inputs.at(0)), "weight_function");
         for (const auto& e : c.expected.at("weights")) {
           auto s = c.frame.set_of(e.at("set").get<std::vector<std::string>>());
           if (!s) fail(s.error().message);
           expect_scalar(w.at(*s), e.at("w").get<double>(), c.tol, "w");
         }
       }},
      {"gbt",
       [](const Ctx& c) { expect_masses(c, need(gbt(per_atom(c, c.params.at("likelihoods"))), "gbt")); }},
      {"from_possibility",
       [](const Ctx& c) {
         expect_masses(c,
                       need(from_possibility(per_atom(c, c.params.at("possibility"))), "from_possibility"));
       }},
      {"pignistic_inverse",
       [](const Ctx& c) {
         expect_masses(c, need(pignistic_inverse(per_atom(c, c.params.at("probs"))), "pignistic_inverse"));
       }},
      {"sl_projected_probability",
       [](const Ctx& c) {
         expect_scalar(need(projected_probability(binomial(c.params.at("__raw_inputs").at(0))),
                            "projected_probability"),
                       c.expected.get<double>(), c.tol);
       }},
      {"sl_cumulative_fusion", binomial_pair(&cumulative_fusion)},
      {"sl_averaging_fusion", binomial_pair(&averaging_fusion)},
      {"sl_constraint_fusion", binomial_pair(&constraint_fusion)},
      {"sl_trust_discounting", binomial_pair(&trust_discounting)},
  };
  return r;
}

// The outcome of running every vector of a vector file.
struct ConformanceReport {
  std::map<std::string, std::pair<int, int>> per_op;  // ok, failed
  std::map<std::string, int> without_runner;          // op -> number of its vectors
  std::vector<std::string> failures;                  // "id (op X): what"
  int vectors_without_runner() const {
    int n = 0;
    for (const auto& [op, k] : without_runner) n += k;
    return n;
  }
};

ConformanceReport run_vectors(const json& vectors) {
  ConformanceReport rep;
  for (const auto& v : vectors) {
    const std::string op = v.at("op").get<std::string>();
    const std::string id = v.at("id").get<std::string>();
    auto it = runners().find(op);
    if (it == runners().end()) {
      ++rep.without_runner[op];
      continue;
    }
    try {
      auto frame = Frame::create(v.at("frame").get<std::vector<std::string>>());
      if (!frame) fail(frame.error().message);
      Ctx c{*frame, {}, v.value("params", json::object()), v.at("expected"), v.at("tol").get<double>()};
      for (const auto& in : v.at("inputs")) {
        if (in.is_array()) c.inputs.push_back(parse_masses(c.frame, in));
      }
      c.params["__raw_inputs"] = v.at("inputs");
      it->second(c);
      ++rep.per_op[op].first;
    } catch (const VectorFailure& f) {
      ++rep.per_op[op].second;
      rep.failures.push_back(id + " (op " + op + "): " + f.what);
    } catch (const std::exception& e) {
      ++rep.per_op[op].second;
      rep.failures.push_back(id + " (op " + op + "): exception " + e.what());
    }
  }
  return rep;
}

}  // namespace

TEST(BeliefConformance, EveryVectorOfEveryOpHasARunnerAndPasses) {
  json doc = load_vectors();
  ASSERT_TRUE(doc.is_object()) << "could not load " << BFTSMPC_DS_VECTORS;
  const auto& vectors = doc.at("vectors");
  ASSERT_EQ(vectors.size(), doc.at("count").get<size_t>())
      << "vector count does not match the file's 'count'";

  const ConformanceReport rep = run_vectors(vectors);
  int total_ok = 0, total_bad = 0;
  std::printf("conformance vectors per op (ok / failed):\n");
  for (const auto& [op, n] : rep.per_op) {
    std::printf("  %-28s %3d / %d\n", op.c_str(), n.first, n.second);
    total_ok += n.first;
    total_bad += n.second;
  }
  for (const auto& [op, n] : rep.without_runner) std::printf("  %-28s %3d NO RUNNER\n", op.c_str(), n);
  std::printf("total: %d ok, %d failed, %d in %zu ops without a runner\n", total_ok, total_bad,
              rep.vectors_without_runner(), rep.without_runner.size());
  for (const auto& f : rep.failures) ADD_FAILURE() << f;
  for (const auto& [op, n] : rep.without_runner)
    ADD_FAILURE() << "op '" << op << "' has no runner: its " << n << " vector(s) were not checked";

  // The minimum set must be exercised.
  for (const char* op :
       {"bel", "pl", "q", "conjunctive", "dempster", "yager", "dubois_prade", "disjunctive", "discount",
        "pignistic", "plausibility_transform", "sl_cumulative_fusion", "sl_projected_probability"}) {
    const auto it = rep.per_op.find(op);
    EXPECT_TRUE(it != rep.per_op.end() && it->second.first > 0)
        << "no vector of required op " << op << " ran";
  }
  EXPECT_EQ(total_ok + total_bad + rep.vectors_without_runner(), static_cast<int>(vectors.size()));
}

// The checks above can fail: an unknown op is reported with its count, a wrong expected value
// and an unparsable vector are failures naming the vector.
TEST(BeliefConformance, UnknownOpAndWrongAnswerAreReported) {
  const json m = json::array({{{"set", {"a"}}, {"m", 0.4}}, {{"set", {"a", "b"}}, {"m", 0.6}}});
  auto vec = [&](const std::string& id, const std::string& op, double expected) {
    return json{{"id", id},
                {"op", op},
                {"frame", {"a", "b"}},
                {"inputs", json::array({m})},
                {"params", {{"query", {"a"}}}},
                {"expected", expected},
                {"tol", 1e-9}};
  };
  json bad_set = vec("bad_set", "bel", 0.4);
  bad_set["params"]["query"] = json::array({"z"});
  const json vectors = json::array({vec("ok", "bel", 0.4), vec("wrong", "pl", 0.5),
                                    vec("u1", "no_such_op", 0), vec("u2", "no_such_op", 0), bad_set});
  const ConformanceReport rep = run_vectors(vectors);
  ASSERT_EQ(rep.without_runner.size(), 1u);
  EXPECT_EQ(rep.without_runner.at("no_such_op"), 2);
  EXPECT_EQ(rep.per_op.at("bel"), std::make_pair(1, 1));
  EXPECT_EQ(rep.per_op.at("pl"), std::make_pair(0, 1));
  ASSERT_EQ(rep.failures.size(), 2u);
  EXPECT_NE(rep.failures[0].find("wrong (op pl): value: got 1"), std::string::npos) << rep.failures[0];
  EXPECT_NE(rep.failures[1].find("bad_set (op bel)"), std::string::npos) << rep.failures[1];
}

// verify_ds.py's extra checks: expected failures and documented facts.
TEST(BeliefConformance, ConstraintFusionOfOpposedDogmaticOpinionsIsTotalConflict) {
  auto r = constraint_fusion({1, 0, 0, 0.5}, {0, 1, 0, 0.5});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("total conflict"), std::string::npos) << r.error().message;
}

TEST(BeliefConformance, DempsterOnDisjointSupportIsTotalConflict) {
  auto a = MassFunction::create(2, {{1, 1.0}});
  auto b = MassFunction::create(2, {{2, 1.0}});
  ASSERT_TRUE(a && b);
  const MassFunction in[] = {*a, *b};
  auto r = dempster(in);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("total conflict"), std::string::npos) << r.error().message;
}

TEST(BeliefConformance, ZadehConflictIs09999) {
  auto frame = *Frame::create({"M", "T", "C"});
  auto a = MassFunction::create(3, {{*frame.set_of({"M"}), 0.99}, {*frame.set_of({"T"}), 0.01}});
  auto b = MassFunction::create(3, {{*frame.set_of({"T"}), 0.01}, {*frame.set_of({"C"}), 0.99}});
  const MassFunction in[] = {*a, *b};
  auto k = conjunctive(in);
  ASSERT_TRUE(k.ok());
  EXPECT_NEAR(k->conflict, 0.9999, 1e-12);
  auto d = dempster(in);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->masses.mass(*frame.set_of({"T"})), 1.0, 1e-9);  // Zadeh's paradox
}

TEST(BeliefConformance, NaryYagerDiffersFromPairwiseYager) {
  auto c1 = *MassFunction::create(3, {{4, 0.5}, {2, 0.2}, {1, 0.3}});
  auto c2 = *MassFunction::create(3, {{2, 0.9}, {1, 0.1}});
  auto c3 = *MassFunction::create(3, {{4, 0.55}, {2, 0.1}, {1, 0.35}});
  const MassFunction all[] = {c1, c2, c3};
  auto nary = yager(all);
  const MassFunction first[] = {c1, c2};
  auto step = yager(first);
  ASSERT_TRUE(nary && step);
  const MassFunction second[] = {step->masses, c3};
  auto seq = yager(second);
  ASSERT_TRUE(seq);
  EXPECT_NEAR(nary->masses.mass(2), 0.0180, 1e-4);
  EXPECT_NEAR(seq->masses.mass(2), 0.0970, 1e-4);
}
