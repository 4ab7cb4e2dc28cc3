// Unit tests of bftsmpc_belief: docs/maths.md §1–5 vectors, theorem 1 on random opinions, edge cases and
// every documented validation error.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "bftsmpc/belief/belief.hpp"
#include "bftsmpc/common/check.hpp"

using bftsmpc::Result;
using namespace bftsmpc::belief;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Frame {a, b, c} helpers: a = bit 0, b = bit 1, c = bit 2.
constexpr FocalSet A = 1, B = 2, C = 4, AB = 3, AC = 5, BC = 6, ABC = 7;

MassFunction mf(int m, std::vector<FocalEntry> e) {
  auto r = MassFunction::create(m, std::move(e));
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

MassFunction opinion(std::vector<double> b, double mu) {
  auto r = MassFunction::from_singletons(b, mu);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

template <typename T>
void expect_error_contains(const Result<T>& r, const std::string& needle) {
  ASSERT_FALSE(r.ok()) << "expected an error containing '" << needle << "'";
  EXPECT_NE(r.error().message.find(needle), std::string::npos) << "message: " << r.error().message;
}

void expect_vec(const std::vector<double>& got, const std::vector<double>& exp, double tol) {
  ASSERT_EQ(got.size(), exp.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], exp[i], tol) << "index " << i;
}

std::vector<double> ok(Result<std::vector<double>> r) {
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? *r : std::vector<double>{};
}

}  // namespace

// ------------------------------------------------------------------ frames and mass functions

TEST(BeliefFrame, BitmaskHelpers) {
  EXPECT_EQ(full_set(1), 1u);
  EXPECT_EQ(full_set(3), 7u);
  EXPECT_EQ(full_set(16), 0xFFFFu);
  EXPECT_EQ(cardinality(ABC), 3);
  EXPECT_EQ(singleton(2), C);
  EXPECT_TRUE(is_within_frame(AB, 2));
  EXPECT_FALSE(is_within_frame(C, 2));
  EXPECT_FALSE(is_within_frame(A, 0));
}

TEST(BeliefFrame, NamesAndSets) {
  auto f = Frame::create({"keep", "change"});
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->size(), 2);
  EXPECT_EQ(*f->set_of({"change", "keep"}), 3u);
  EXPECT_EQ(*f->set_of({"keep", "keep"}), 1u);
  EXPECT_EQ(*f->set_of({}), 0u);
  EXPECT_EQ(f->names_of(2), std::vector<std::string>{"change"});
  expect_error_contains(f->set_of({"stop"}), "'stop'");
}

TEST(BeliefFrame, ValidationErrors) {
  expect_error_contains(Frame::create({}), "frame is empty");
  expect_error_contains(Frame::create({"a", ""}), "candidate 1 has an empty name");
  expect_error_contains(Frame::create({"a", "b", "a"}), "'a' appears twice");
  std::vector<std::string> many;
  for (int i = 0; i < 17; ++i) many.push_back(std::string(1, static_cast<char>('a' + i)));
  expect_error_contains(Frame::create(many), "17 candidates");
  many.pop_back();
  EXPECT_TRUE(Frame::create(many).ok());
  expect_error_contains(validate_frame_size(0), "frame size 0");
  expect_error_contains(validate_frame_size(17), "frame size 17");
}

TEST(BeliefMassFunction, ValidationErrorsNameTheValue) {
  expect_error_contains(MassFunction::create(2, {{A, -0.1}, {B, 1.1}}),
                        "mass -0.1 of focal set {0} is negative");
  expect_error_contains(MassFunction::create(2, {{A, kNaN}, {B, 1.0}}), "nan");
  expect_error_contains(MassFunction::create(2, {{A, kInf}}), "inf");
  expect_error_contains(MassFunction::create(2, {{A, 0.4}, {B, 0.5}}), "masses sum to 0.9");
  expect_error_contains(MassFunction::create(2, {{A, 0.5}, {C, 0.5}}),
                        "focal set {2} is outside the frame of 2");
  expect_error_contains(MassFunction::create(0, {}), "frame size 0");
  expect_error_contains(MassFunction::create(17, {}), "frame size 17");
  expect_error_contains(MassFunction::create(2, {{0, 0.2}, {A, 0.8}}), "mass 0.2 on the empty set");
  MassOptions bad;
  bad.sum_tolerance = -1;
  expect_error_contains(MassFunction::create(2, {{A, 1}}, bad), "sum_tolerance=-1");
  expect_error_contains(MassFunction::create(2, {}), "masses sum to 0");
}

TEST(BeliefMassFunction, DuplicateFocalSetsAreMergedBySumming) {
  auto m = MassFunction::create(2, {{A, 0.3}, {B, 0.5}, {A, 0.2}});
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->focal().size(), 2u);
  EXPECT_DOUBLE_EQ(m->mass(A), 0.5);
  // The merged masses are validated like any other: here they sum to 1.2.
  expect_error_contains(MassFunction::create(2, {{A, 0.5}, {B, 0.5}, {A, 0.2}}), "masses sum to 1.2");
}

TEST(BeliefMassFunction, ZeroMassesDroppedAndSorted) {
  auto m = mf(3, {{ABC, 0.5}, {B, 0.0}, {A, 0.5}});
  ASSERT_EQ(m.focal().size(), 2u);
  EXPECT_EQ(m.focal()[0].set, A);
  EXPECT_EQ(m.focal()[1].set, ABC);
  EXPECT_DOUBLE_EQ(m.uncertainty(), 0.5);
  EXPECT_EQ(m.singleton_masses(), (std::vector<double>{0.5, 0, 0}));
}

TEST(BeliefMassFunction, OpenWorldAndUnnormalisedOnRequest) {
  MassOptions o;
  o.allow_empty_set = true;
  o.require_unit_sum = false;
  auto m = MassFunction::create(2, {{0, 0.4}, {A, 1.2}}, o);
  ASSERT_TRUE(m.ok());
  EXPECT_DOUBLE_EQ(m->empty_mass(), 0.4);
  EXPECT_DOUBLE_EQ(m->total(), 1.6);
  expect_error_contains(validate_opinion(*m), "mass 0.4 on the empty set");
}

TEST(BeliefMassFunction, FromSingletonsErrors) {
  std::vector<double> none;
  expect_error_contains(MassFunction::from_singletons(none, 1.0), "frame size 0");
  expect_error_contains(MassFunction::from_singletons(std::vector<double>{0.5, -0.5}, 1.0),
                        "belief -0.5 of candidate 1");
  expect_error_contains(MassFunction::from_singletons(std::vector<double>{0.5, 0.5}, kNaN),
                        "uncertainty nan");
  expect_error_contains(MassFunction::from_singletons(std::vector<double>{0.5, 0.4}, 0.5),
                        "masses sum to 1.4");
}

TEST(BeliefFunctions, BelPlCommonality) {
  // {a:.3, b:.1, ab:.2, bc:.1, abc:.3}
  auto m = mf(3, {{A, .3}, {B, .1}, {AB, .2}, {BC, .1}, {ABC, .3}});
  EXPECT_NEAR(belief(m, A), 0.3, 1e-15);
  EXPECT_NEAR(belief(m, AB), 0.6, 1e-15);
  EXPECT_NEAR(belief(m, ABC), 1.0, 1e-15);
  EXPECT_NEAR(belief(m, 0), 0.0, 1e-15);
  EXPECT_NEAR(plausibility(m, A), 0.8, 1e-15);
  EXPECT_NEAR(plausibility(m, C), 0.4, 1e-15);
  EXPECT_NEAR(commonality(m, B), 0.7, 1e-15);
  EXPECT_NEAR(commonality(m, BC), 0.4, 1e-15);
  EXPECT_NEAR(commonality(m, 0), 1.0, 1e-15);
  expect_vec(singleton_plausibilities(m), {0.8, 0.7, 0.4}, 1e-15);
  for (FocalSet s = 0; s <= ABC; ++s) EXPECT_NEAR(plausibility(m, s), 1.0 - belief(m, ABC & ~s), 1e-15);
  EXPECT_THROW((void)belief(m, 8), bftsmpc::InternalError);  // outside the frame: a bug
}

// ------------------------------------------------------------------ transforms (docs/maths.md §3)

struct TransformVector {
  MassFunction m;
  std::vector<double> ip, eq9, betp, plt;
};

TEST(BeliefTransforms, MathMdTable) {
  std::vector<TransformVector> vs = {
      {opinion({0.4, 0.1}, 0.5), {0.6, 0.4}, {0.8, 0.2}, {0.65, 0.35}, {0.6, 0.4}},
      {opinion({0.5, 0.2, 0.0}, 0.3),
       {0.556962, 0.291139, 0.151899},
       {5.0 / 7, 2.0 / 7, 0},
       {0.6, 0.3, 0.1},
       {0.5, 0.3125, 0.1875}},
      {mf(3, {{A, .3}, {B, .1}, {AB, .2}, {BC, .1}, {ABC, .3}}),
       {0.465747, 0.325789, 0.208464},
       {0.75, 0.25, 0},
       {0.5, 0.35, 0.15},
       {0.421053, 0.368421, 0.210526}},
      {mf(3, {{A, .1}, {ABC, .9}}),
       {0.37931, 0.310345, 0.310345},
       {1, 0, 0},
       {0.4, 0.3, 0.3},
       {1 / 2.8, .9 / 2.8, .9 / 2.8}},
      // No singleton mass: eq. (9) is 0/0, the defined answer is uniform.
      {mf(3, {{BC, .2}, {AB, .5}, {ABC, .3}}),
       {0.366013, 0.359477, 0.27451},
       {1.0 / 3, 1.0 / 3, 1.0 / 3},
       {0.35, 0.45, 0.2},
       {.8 / 2.3, 1 / 2.3, .5 / 2.3}},
  };
  for (size_t k = 0; k < vs.size(); ++k) {
    SCOPED_TRACE("vector " + std::to_string(k));
    const auto& v = vs[k];
    expect_vec(ok(inverse_plausibility(v.m)), v.ip, 1e-6);
    if (!v.eq9.empty()) expect_vec(ok(normalized_singletons(v.m)), v.eq9, 1e-12);
    expect_vec(ok(pignistic(v.m)), v.betp, 1e-12);
    if (!v.plt.empty()) expect_vec(ok(plausibility_transform(v.m)), v.plt, 1e-6);
  }
}

TEST(BeliefTransforms, NormalizedSingletonsUnderTotalIgnoranceIsUniform) {
  expect_vec(ok(normalized_singletons(MassFunction::vacuous(4))), {0.25, 0.25, 0.25, 0.25}, 0);
  // Only unions: still no singleton mass.
  expect_vec(ok(normalized_singletons(mf(3, {{AB, 0.5}, {BC, 0.5}}))), {1.0 / 3, 1.0 / 3, 1.0 / 3}, 1e-15);
}

TEST(BeliefTransforms, IpOfVacuousIsUniformAndOfBayesianIsIdentity) {
  expect_vec(ok(inverse_plausibility(MassFunction::vacuous(3))), {1.0 / 3, 1.0 / 3, 1.0 / 3}, 1e-15);
  expect_vec(ok(inverse_plausibility(opinion({0.2, 0.3, 0.5}, 0.0))), {0.2, 0.3, 0.5}, 1e-15);
}

TEST(BeliefTransforms, RejectNonOpinions) {
  MassOptions o;
  o.allow_empty_set = true;
  auto conflicted = *MassFunction::create(2, {{0, 0.3}, {A, 0.7}}, o);
  expect_error_contains(inverse_plausibility(conflicted), "mass 0.3 on the empty set");
  expect_error_contains(normalized_singletons(conflicted), "mass 0.3 on the empty set");
  o.require_unit_sum = false;
  auto all_empty = *MassFunction::create(2, {{0, 1.0}}, o);
  expect_error_contains(pignistic(all_empty), "nothing to distribute");
  expect_error_contains(plausibility_transform(all_empty), "plausibility 0");
  auto unnormalised = *MassFunction::create(2, {{A, 0.5}}, o);
  expect_error_contains(pignistic(unnormalised), "masses sum to 0.5");
  // Pignistic divides by 1 − m(∅).
  expect_vec(ok(pignistic(conflicted)), {1.0, 0.0}, 1e-15);
}

TEST(BeliefTransforms, ProjectedProbability) {
  auto m = mf(3, {{A, .3}, {B, .1}, {AB, .2}, {BC, .1}, {ABC, .3}});
  const std::vector<double> uniform{1.0 / 3, 1.0 / 3, 1.0 / 3};
  expect_vec(ok(projected_probability(m, uniform)), ok(pignistic(m)), 1e-15);  // uniform a: BetP
  const std::vector<double> a{0.5, 0.25, 0.25};
  // a: .3 + .2·(2/3) + .3·.5 ; b: .1 + .2/3 + .1·.5 + .3·.25 ; c: .1·.5 + .3·.25
  expect_vec(ok(projected_probability(m, a)),
             {0.3 + 0.2 * 2 / 3 + 0.15, 0.1 + 0.2 / 3 + 0.05 + 0.075, 0.05 + 0.075}, 1e-15);
  const std::vector<double> zero_c{0.5, 0.5, 0.0};
  auto p = ok(projected_probability(mf(3, {{C, 0.5}, {ABC, 0.5}}), zero_c));
  expect_vec(p, {0.25, 0.25, 0.5}, 1e-15);
  expect_error_contains(projected_probability(m, std::vector<double>{0.5, 0.5}), "2 base rates");
  expect_error_contains(projected_probability(m, std::vector<double>{0.5, 0.6, -0.1}),
                        "base rate -0.1 of candidate 2");
  expect_error_contains(projected_probability(m, std::vector<double>{0.5, 0.6, 0.1}),
                        "base rates sum to 1.2");
}

TEST(BeliefTransforms, MethodNames) {
  for (auto m : {TransformMethod::inverse_plausibility, TransformMethod::normalized_singletons,
                 TransformMethod::pignistic, TransformMethod::plausibility}) {
    EXPECT_EQ(*parse_transform_method(to_string(m)), m);
  }
  expect_error_contains(parse_transform_method("ip"),
                        "unknown transform method 'ip' (valid: inverse_plausibility, normalized_singletons, "
                        "pignistic, plausibility)");
  expect_vec(ok(transform(opinion({0.4, 0.1}, 0.5), TransformMethod::inverse_plausibility)), {0.6, 0.4},
             1e-12);
}

// Theorem 1 of the paper: b_θi <= p_θi <= Pl(θi) and Σ p = 1, on random opinions (fixed seed).
TEST(BeliefTransforms, Theorem1OnRandomOpinions) {
  std::mt19937_64 rng(20240710);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const int m = 2 + static_cast<int>(rng() % 7);  // 2..8
    const FocalSet full = full_set(m);
    const int n_focal = 1 + static_cast<int>(rng() % 8);
    std::vector<FocalEntry> e;
    double sum = 0;
    for (int k = 0; k < n_focal; ++k) {
      FocalSet s = 0;
      while (s == 0) s = static_cast<FocalSet>(rng()) & full;
      // Sometimes give zero mass (dropped), sometimes include Θ explicitly.
      double x = (rng() % 10 == 0) ? 0.0 : u01(rng);
      e.push_back({(rng() % 4 == 0) ? full : s, x});
      sum += x;
    }
    if (sum == 0) continue;
    for (auto& x : e) x.mass /= sum;
    auto mfun = MassFunction::create(m, e);
    ASSERT_TRUE(mfun.ok()) << mfun.error().message;
    auto p = inverse_plausibility(*mfun);
    ASSERT_TRUE(p.ok()) << p.error().message;
    const auto b = mfun->singleton_masses();
    const auto pl = singleton_plausibilities(*mfun);
    double total = 0;
    for (int i = 0; i < m; ++i) {
      const size_t ui = static_cast<size_t>(i);
      ASSERT_LE(b[ui], (*p)[ui] + 1e-12) << "trial " << trial << " candidate " << i;
      ASSERT_LE((*p)[ui], pl[ui] + 1e-12) << "trial " << trial << " candidate " << i;
      total += (*p)[ui];
    }
    ASSERT_NEAR(total, 1.0, 1e-12) << "trial " << trial;
    // The other transforms are probabilities too (BetP and Pl-transform lie in [0, 1], sum 1).
    for (auto method : {TransformMethod::normalized_singletons, TransformMethod::pignistic,
                        TransformMethod::plausibility}) {
      auto q = transform(*mfun, method);
      ASSERT_TRUE(q.ok());
      double s = 0;
      for (double x : *q) {
        ASSERT_GE(x, -1e-15);
        s += x;
      }
      ASSERT_NEAR(s, 1.0, 1e-12);
    }
    ++checked;
  }
  EXPECT_GT(checked, 4900);
}

TEST(BeliefTransforms, IpEqualsPlausibilityTransformForTwoCandidatesWithThetaTheOnlyUnion) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    double b1 = u01(rng), b2 = u01(rng), mu = u01(rng);
    const double s = b1 + b2 + mu;
    auto m = opinion({b1 / s, b2 / s}, mu / s);
    auto ip = ok(inverse_plausibility(m));
    auto plt = ok(plausibility_transform(m));
    ASSERT_NEAR(ip[0], plt[0], 1e-12) << trial;
    ASSERT_NEAR(ip[1], plt[1], 1e-12) << trial;
  }
}

// ------------------------------------------------------------------ combination (docs/maths.md §2)

TEST(BeliefCombination, ConjunctiveKeepsConflictOnTheEmptySet) {
  const MassFunction in[] = {opinion({0.5, 0.1}, 0.4), opinion({0.1, 0.5}, 0.4)};
  auto c = conjunctive(in);
  ASSERT_TRUE(c.ok());
  // K = .5·.5 + .1·.1 = .26
  EXPECT_NEAR(c->conflict, 0.26, 1e-15);
  EXPECT_NEAR(c->masses.empty_mass(), 0.26, 1e-15);
  EXPECT_NEAR(c->masses.mass(A), 0.05 + 0.2 + 0.04, 1e-15);
  EXPECT_NEAR(c->masses.total(), 1.0, 1e-15);
  auto d = dempster(in);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->masses.mass(A), 0.29 / 0.74, 1e-15);
  EXPECT_NEAR(d->masses.empty_mass(), 0.0, 0);
  EXPECT_NEAR(d->conflict, 0.26, 1e-15);
  auto y = yager(in);
  ASSERT_TRUE(y.ok());
  EXPECT_NEAR(y->masses.uncertainty(), 0.16 + 0.26, 1e-15);
  auto dp = dubois_prade(in);
  ASSERT_TRUE(dp.ok());
  EXPECT_NEAR(dp->masses.uncertainty(), 0.16 + 0.26, 1e-15);  // {a}∪{b} = Θ here
  EXPECT_NEAR(dp->conflict, 0.26, 1e-15);
  auto dj = disjunctive(in);
  ASSERT_TRUE(dj.ok());
  EXPECT_NEAR(dj->masses.mass(A), 0.05, 1e-15);
  EXPECT_NEAR(dj->masses.total(), 1.0, 1e-15);
}

TEST(BeliefCombination, ErrorsAreValues) {
  std::vector<MassFunction> none;
  expect_error_contains(conjunctive(none), "no input mass functions");
  const MassFunction mixed[] = {MassFunction::vacuous(2), MassFunction::vacuous(3)};
  for (auto rule : {CombinationRule::conjunctive, CombinationRule::dempster, CombinationRule::yager,
                    CombinationRule::dubois_prade, CombinationRule::disjunctive, CombinationRule::cumulative,
                    CombinationRule::weighted}) {
    SCOPED_TRACE(std::string(to_string(rule)));
    expect_error_contains(combine(mixed, rule), "input 1 has a frame of 3 candidates, input 0 has 2");
    EXPECT_EQ(*parse_combination_rule(to_string(rule)), rule);
  }
  const MassFunction disjoint[] = {opinion({1, 0}, 0), opinion({0, 1}, 0)};
  expect_error_contains(dempster(disjoint), "total conflict: K=1");
  expect_error_contains(parse_combination_rule("murphy"),
                        "unknown combination rule 'murphy' (valid: conjunctive, dempster");
}

TEST(BeliefCombination, Discount) {
  auto m = opinion({0.5, 0.1}, 0.4);
  auto d = discount(m, 0.1);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->mass(A), 0.45, 1e-15);
  EXPECT_NEAR(d->mass(B), 0.09, 1e-15);
  EXPECT_NEAR(d->uncertainty(), 0.46, 1e-15);
  auto full = discount(m, 1.0);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->focal().size(), 1u);
  EXPECT_DOUBLE_EQ(full->uncertainty(), 1.0);
  auto none = discount(m, 0.0);
  EXPECT_DOUBLE_EQ(none->mass(A), 0.5);
  expect_error_contains(discount(m, -0.1), "discount_rate=-0.1 must be in [0, 1]");
  expect_error_contains(discount(m, 1.5), "discount_rate=1.5");
  expect_error_contains(discount(m, kNaN), "discount_rate=nan");
  expect_error_contains(weaken(m, 2), "weakening_rate=2");
}

TEST(BeliefCombination, OtherErrors) {
  auto m = opinion({0.5, 0.1}, 0.4);
  expect_error_contains(condition(m, 0, true), "conditioning set is empty");
  expect_error_contains(condition(m, C, true), "outside the frame");
  expect_error_contains(weight_function(opinion({0.5, 0.5}, 0)), "dogmatic");
  expect_error_contains(cautious(m, MassFunction::vacuous(3)), "frames of 2 and 3");
  MassOptions o;
  o.allow_empty_set = true;
  o.require_unit_sum = false;
  expect_error_contains(normalize_dempster(*MassFunction::create(2, {{0, 1.0}}, o)), "total conflict");
  expect_error_contains(normalize_sum(*MassFunction::create(2, {}, o)), "total mass 0");
  std::vector<MassFunction> none;
  expect_error_contains(average(none), "no input");
}

// ------------------------------------------------------------------ fusion (docs/maths.md §2)

TEST(BeliefFusion, MathMdVectors) {
  auto b1 = opinion({0.5, 0.1}, 0.4), b2 = opinion({0.1, 0.5}, 0.4);
  auto cbf = cumulative_fusion(b1, b2);
  ASSERT_TRUE(cbf.ok());
  EXPECT_NEAR(cbf->mass(A), 0.375, 1e-15);
  EXPECT_NEAR(cbf->mass(B), 0.375, 1e-15);
  EXPECT_NEAR(cbf->uncertainty(), 0.25, 1e-15);
  auto doc = degree_of_conflict(b1, b2);
  ASSERT_TRUE(doc.ok());
  EXPECT_NEAR(*doc, 0.4, 1e-15);
  const MassFunction sources[] = {b1, b2};
  auto step = conflict_to_uncertainty(*cbf, sources);
  ASSERT_TRUE(step.ok());
  EXPECT_NEAR(step->mass(A), 0.225, 1e-15);
  EXPECT_NEAR(step->mass(B), 0.225, 1e-15);
  EXPECT_NEAR(step->uncertainty(), 0.55, 1e-15);
  auto wbf = weighted_fusion(b1, b2);
  ASSERT_TRUE(wbf.ok());
  EXPECT_NEAR(wbf->mass(A), 0.3, 1e-15);
  EXPECT_NEAR(wbf->mass(B), 0.3, 1e-15);
  EXPECT_NEAR(wbf->uncertainty(), 0.4, 1e-15);
  auto via_combine = combine(sources, CombinationRule::cumulative);
  ASSERT_TRUE(via_combine.ok());
  EXPECT_NEAR(via_combine->masses.mass(A), 0.375, 1e-15);
  EXPECT_NEAR(via_combine->conflict, 0.26, 1e-15);
}

TEST(BeliefFusion, UnionFocalSetsElementWise) {
  auto a = mf(3, {{AB, 0.5}, {ABC, 0.5}}), b = mf(3, {{A, 0.5}, {ABC, 0.5}});
  auto c = cumulative_fusion(a, b);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->mass(AB), 1.0 / 3, 1e-15);
  EXPECT_NEAR(c->mass(A), 1.0 / 3, 1e-15);
  EXPECT_NEAR(c->uncertainty(), 1.0 / 3, 1e-15);
  auto w = weighted_fusion(a, b);
  ASSERT_TRUE(w.ok());
  EXPECT_NEAR(w->mass(AB), 0.25, 1e-15);  // (.5·.5·.5)/(.5)
  EXPECT_NEAR(w->mass(A), 0.25, 1e-15);
  EXPECT_NEAR(w->uncertainty(), 0.5, 1e-15);
  auto av = averaging_fusion(a, b);
  ASSERT_TRUE(av.ok());
  EXPECT_NEAR(av->mass(AB), 0.25, 1e-15);
  EXPECT_NEAR(av->uncertainty(), 0.5, 1e-15);
}

TEST(BeliefFusion, DogmaticAndVacuousCases) {
  auto d1 = opinion({1, 0}, 0), d2 = opinion({0, 1}, 0);
  auto c = cumulative_fusion(d1, d2);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->mass(A), 0.5, 0);
  EXPECT_NEAR(c->uncertainty(), 0, 0);
  auto w = weighted_fusion(d1, d2);
  EXPECT_NEAR(w->mass(B), 0.5, 0);
  auto vv = weighted_fusion(MassFunction::vacuous(2), MassFunction::vacuous(2));
  ASSERT_TRUE(vv.ok());
  EXPECT_DOUBLE_EQ(vv->uncertainty(), 1.0);
  // Vacuous ⊕ x = x for CBF and WBF.
  auto x = opinion({0.6, 0.1}, 0.3);
  for (auto r :
       {cumulative_fusion(MassFunction::vacuous(2), x), weighted_fusion(MassFunction::vacuous(2), x)}) {
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->mass(A), 0.6, 1e-15);
    EXPECT_NEAR(r->uncertainty(), 0.3, 1e-15);
  }
  EXPECT_NEAR(*degree_of_conflict(MassFunction::vacuous(2), d1), 0.0, 0);
  EXPECT_NEAR(*degree_of_conflict(d1, d2), 1.0, 1e-15);
  const MassFunction opposed[] = {d1, d2};
  auto all_conflict = conflict_to_uncertainty(*c, opposed);
  ASSERT_TRUE(all_conflict.ok());
  EXPECT_DOUBLE_EQ(all_conflict->uncertainty(), 1.0);
  const MassFunction one[] = {x};
  EXPECT_NEAR(conflict_to_uncertainty(x, one)->mass(A), 0.6, 0);
}

TEST(BeliefFusion, InputsMustBeOpinions) {
  MassOptions o;
  o.allow_empty_set = true;
  auto bad = *MassFunction::create(2, {{0, 0.5}, {A, 0.5}}, o);
  auto good = opinion({0.5, 0.5}, 0);
  expect_error_contains(cumulative_fusion(good, bad),
                        "cumulative_fusion: input 1 not an opinion: mass 0.5 on the empty set");
  expect_error_contains(weighted_fusion(bad, good), "weighted_fusion: input 0 not an opinion");
  expect_error_contains(cumulative_fusion(good, MassFunction::vacuous(3)), "frames of 2 and 3");
  std::vector<MassFunction> none;
  expect_error_contains(cumulative_fusion(none), "no input");
  expect_error_contains(time_update(good, good, -1), "dogmatic_tolerance=-1");
  const MassFunction srcs[] = {good, MassFunction::vacuous(3)};
  expect_error_contains(conflict_to_uncertainty(good, srcs), "source 1 has a frame of 3");
}

TEST(BeliefFusion, InitialOpinionAndTimeUpdate) {
  auto w0 = initial_opinion(4);
  ASSERT_TRUE(w0.ok());
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(w0->mass(singleton(i)), 0.025, 1e-15);
  EXPECT_NEAR(w0->uncertainty(), 0.9, 1e-15);
  expect_error_contains(initial_opinion(0), "frame size 0");
  // Repeated updates with one measurement opinion move the estimate towards it, without jumping.
  auto est = *initial_opinion(2);
  auto meas = opinion({0.7, 0.1}, 0.2);
  double prev_a = est.mass(A);
  for (int k = 0; k < 20; ++k) {
    auto next = time_update(est, meas);
    ASSERT_TRUE(next.ok());
    EXPECT_GT(next->mass(A), prev_a - 1e-15);
    EXPECT_LE(next->mass(A), 0.7 + 1e-12);
    prev_a = next->mass(A);
    est = *next;
  }
  EXPECT_GT(prev_a, 0.6);
  // A dogmatic measurement replaces the estimate.
  auto dog = opinion({0.0, 1.0}, 0.0);
  auto r = time_update(est, dog);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->mass(B), 1.0);
}

TEST(BeliefFusion, BinomialOpinionValidation) {
  expect_error_contains(validate(BinomialOpinion{0.5, 0.6, 0.0, 0.5}), "= 1.1, not 1");
  expect_error_contains(validate(BinomialOpinion{0.5, 0.5, 0.0, 1.5}), "base_rate=1.5");
  expect_error_contains(projected_probability(BinomialOpinion{-0.1, 0.6, 0.5, 0.5}), "belief=-0.1");
  EXPECT_NEAR(*projected_probability(BinomialOpinion{0.2, 0.3, 0.5, 0.4}), 0.4, 1e-15);
}

// ------------------------------------------------------------------ evidence from measurements

TEST(BeliefEvidence, LikelihoodBeliefs) {
  const std::vector<double> y{0.0, 3.5};
  const std::vector<double> sigma{1.0};
  expect_vec(ok(likelihood_beliefs(1.75, y, sigma)), {0.5, 0.5}, 1e-15);
  expect_vec(ok(likelihood_beliefs(0.3, y, 0.7)),
             ok(likelihood_beliefs(0.3, y, std::vector<double>{0.7, 0.7})), 1e-15);
  expect_error_contains(likelihood_beliefs(0.3, y, 0.0), "sigma 0 of candidate 0");
  auto b = ok(likelihood_beliefs(0.5, y, sigma));
  // b0/b1 = exp(-(0.5² - 3²)/2)
  EXPECT_NEAR(b[0] / b[1], std::exp(-(0.25 - 9.0) / 2.0), 1e-9);
  EXPECT_NEAR(b[0] + b[1], 1.0, 1e-15);
  // Far from every candidate: still defined (log space), the nearer one wins.
  expect_vec(ok(likelihood_beliefs(1e6, y, sigma)), {0.0, 1.0}, 1e-15);
  // Per-candidate sigma includes the 1/σ normalisation.
  const std::vector<double> sig2{1.0, 2.0};
  const std::vector<double> same{0.0, 0.0};
  expect_vec(ok(likelihood_beliefs(0.0, same, sig2)), {2.0 / 3, 1.0 / 3}, 1e-15);
}

TEST(BeliefEvidence, LikelihoodBeliefsErrors) {
  const std::vector<double> y{0.0, 3.5};
  std::vector<double> none;
  expect_error_contains(likelihood_beliefs(0, none, std::vector<double>{1.0}), "0 candidates");
  expect_error_contains(likelihood_beliefs(0, y, std::vector<double>{1, 1, 1}), "3 sigmas for 2 candidates");
  expect_error_contains(likelihood_beliefs(0, y, std::vector<double>{0.0}), "sigma 0 of candidate 0");
  expect_error_contains(likelihood_beliefs(0, y, std::vector<double>{1.0, -2.0}), "sigma -2 of candidate 1");
  expect_error_contains(likelihood_beliefs(kNaN, y, std::vector<double>{1.0}), "z=nan");
  expect_error_contains(likelihood_beliefs(0, std::vector<double>{0, kInf}, std::vector<double>{1.0}),
                        "prediction inf of candidate 1");
}

TEST(BeliefEvidence, OpinionFromBeliefs) {
  auto o = opinion_from_beliefs(std::vector<double>{0.75, 0.25}, 0.2);
  ASSERT_TRUE(o.ok());
  EXPECT_NEAR(o->mass(A), 0.6, 1e-15);
  EXPECT_NEAR(o->mass(B), 0.2, 1e-15);
  EXPECT_NEAR(o->uncertainty(), 0.2, 1e-15);
  expect_error_contains(opinion_from_beliefs(std::vector<double>{0.75, 0.25}, 1.2), "uncertainty 1.2");
  expect_error_contains(opinion_from_beliefs(std::vector<double>{0.75, 0.5}, 0.2), "beliefs sum to 1.25");
}

TEST(BeliefEvidence, PerturbationEstimator) {
  PerturbationConfig cfg;
  cfg.gain = 0.1;
  cfg.window = 4;
  auto est = PerturbationEstimator::create(2, cfg);
  ASSERT_TRUE(est.ok());
  const std::vector<double> left{1.0, 0.0}, right{0.0, 1.0};
  EXPECT_DOUBLE_EQ(*est->update(left), 0.0);  // one vector: no jump yet
  EXPECT_NEAR(*est->update(right), std::tanh(0.1 * 2), 1e-15);
  EXPECT_NEAR(*est->update(left), std::tanh(0.1 * 4), 1e-15);
  EXPECT_NEAR(*est->update(right), std::tanh(0.1 * 6), 1e-15);
  EXPECT_NEAR(*est->update(left), std::tanh(0.1 * 6), 1e-15);  // window full: W − 1 = 3 jumps
  EXPECT_EQ(est->size(), 4u);
  // A steady TP: the jumps leave the window and μ decays to 0.
  EXPECT_NEAR(*est->update(left), std::tanh(0.1 * 4), 1e-15);
  EXPECT_NEAR(*est->update(left), std::tanh(0.1 * 2), 1e-15);
  EXPECT_NEAR(*est->update(left), 0.0, 1e-15);
  // Bad input leaves the state unchanged.
  expect_error_contains(est->update(std::vector<double>{0.5, 0.5, 0.0}), "3 entries, the frame has 2");
  expect_error_contains(est->update(std::vector<double>{0.7, 0.7}), "beliefs sum to 1.4");
  expect_error_contains(est->update(std::vector<double>{1.5, -0.5}), "belief 1.5 of candidate 0");
  EXPECT_EQ(est->size(), 4u);
  auto o = est->update_opinion(right);
  ASSERT_TRUE(o.ok());
  EXPECT_NEAR(o->uncertainty(), std::tanh(0.1 * 2), 1e-15);
  EXPECT_NEAR(o->mass(B), 1.0 - std::tanh(0.1 * 2), 1e-15);
  est->reset();
  EXPECT_EQ(est->size(), 0u);
  EXPECT_DOUBLE_EQ(est->uncertainty(), 0.0);
}

TEST(BeliefEvidence, PerturbationConfigValidation) {
  PerturbationConfig d;
  EXPECT_DOUBLE_EQ(d.gain, 0.02);
  EXPECT_EQ(d.window, 100);
  EXPECT_TRUE(d.validate().ok());
  PerturbationConfig bad{-1.0, 1};
  auto s = bad.validate();
  expect_error_contains(s, "gain=-1 must be finite and > 0");
  expect_error_contains(s, "window=1 must be >= 2");  // both reported at once
  expect_error_contains(PerturbationEstimator::create(2, bad), "gain=-1");
  expect_error_contains(PerturbationEstimator::create(0, d), "frame size 0");
}

// ------------------------------------------------------------------ tightening (docs/maths.md §4)

TEST(BeliefTightening, MathMdVectors) {
  struct V {
    double pl, mu, factor;
  };
  for (const V& v : {V{0.9, 0.5, 0.680395}, V{0.6, 0.5, 0.561231}, V{0.6, 0.6, 0.5}, V{0.9, 0.1, 0.925875},
                     V{0.9, 0.0, 1.0}, V{0.15, 0.1, 2.828427}, V{0.15, 0.01, 32768.0}}) {
    auto t = tightening_factor(v.pl, v.mu, 0.5, 0.2);
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_FALSE(t->ignore);
    EXPECT_NEAR(t->factor, v.factor, 1e-6 * std::max(1.0, v.factor)) << "pl=" << v.pl << " mu=" << v.mu;
  }
}

TEST(BeliefTightening, EdgeCases) {
  // sgn = 0: Pl = α gives λ = 0 and factor 1 exactly.
  auto eq = *tightening_factor(0.2, 0.1, 0.5, 0.2);
  EXPECT_FALSE(eq.ignore);
  EXPECT_EQ(eq.factor, 1.0);
  EXPECT_EQ(eq.lambda, 0.0);
  // No tightening when μ = 0 and Pl > α.
  EXPECT_EQ(tightening_factor(0.5, 0.0, 0.5, 0.2)->factor, 1.0);
  // Strongest tightening (γ) when μ = Pl.
  EXPECT_NEAR(tightening_factor(1.0, 1.0, 0.3, 0.2)->factor, 0.3, 1e-15);
  // Pl < α with μ = 0: the candidate is ignored explicitly, not γ^(−∞).
  auto ign = *tightening_factor(0.1, 0.0, 0.5, 0.2);
  EXPECT_TRUE(ign.ignore);
  EXPECT_TRUE(std::isfinite(ign.factor));
  // Pl = 0 forces μ = 0: ignored.
  EXPECT_TRUE(tightening_factor(0.0, 0.0, 0.5, 0.2)->ignore);
  // μ tiny: γ^λ would overflow: ignored.
  EXPECT_TRUE(tightening_factor(0.15, 1e-5, 0.5, 0.2)->ignore);
  // Large but finite relaxation stays a factor.
  auto big = *tightening_factor(0.15, 0.001, 0.5, 0.2);
  EXPECT_FALSE(big.ignore);
  EXPECT_NEAR(big.factor, std::pow(2.0, 150.0), 1e-6 * std::pow(2.0, 150.0));
  EXPECT_NEAR(big.lambda, -150.0, 1e-9);
}

TEST(BeliefTightening, BoundsOnRandomInputs) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const double gamma = 0.05 + 0.9 * u01(rng), alpha = 0.05 + 0.9 * u01(rng);
    const double pl = u01(rng), mu = pl * u01(rng);
    auto t = tightening_factor(pl, mu, gamma, alpha);
    ASSERT_TRUE(t.ok()) << t.error().message;
    if (t->ignore) continue;
    ASSERT_TRUE(std::isfinite(t->factor));
    if (pl > alpha) {
      ASSERT_GE(t->factor, gamma - 1e-15);
      ASSERT_LE(t->factor, 1.0 + 1e-15);
    } else if (pl < alpha) {
      ASSERT_GE(t->factor, 1.0 / gamma * (1 - 1e-12));
    }
  }
}

TEST(BeliefTightening, ValidationErrors) {
  expect_error_contains(tightening_factor(0.9, 0.5, 0.0, 0.2), "gamma=0 must be in (0, 1)");
  expect_error_contains(tightening_factor(0.9, 0.5, 1.0, 0.2), "gamma=1 must be in (0, 1)");
  expect_error_contains(tightening_factor(0.9, 0.5, kNaN, 0.2), "gamma=nan");
  expect_error_contains(tightening_factor(0.9, 0.5, 0.5, 0.0), "alpha=0 must be in (0, 1)");
  expect_error_contains(tightening_factor(0.9, 0.5, 0.5, 1.2), "alpha=1.2");
  expect_error_contains(tightening_factor(1.1, 0.5, 0.5, 0.2), "pl=1.1 must be in [0, 1]");
  expect_error_contains(tightening_factor(kInf, 0.5, 0.5, 0.2), "pl=inf");
  expect_error_contains(tightening_factor(0.9, -0.1, 0.5, 0.2), "mu=-0.1 must be in [0, 1]");
  expect_error_contains(tightening_factor(0.5, 0.6, 0.5, 0.2), "mu=0.6 exceeds pl=0.5");
}

// ------------------------------------------------------------------ risk mapping (docs/maths.md §5)

TEST(BeliefRisk, MethodNamesRoundTrip) {
  const std::vector<std::string> names{"most_likely", "all", "probability", "inverse_plausibility",
                                       "tightening"};
  ASSERT_EQ(all_risk_methods().size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(to_string(all_risk_methods()[i]), names[i]);
    EXPECT_EQ(*parse_risk_method(names[i]), all_risk_methods()[i]);
  }
  expect_error_contains(
      parse_risk_method("IP"),
      "unknown risk method 'IP' (valid: most_likely, all, probability, inverse_plausibility, tightening)");
  expect_error_contains(parse_risk_method(""), "unknown risk method ''");
}

TEST(BeliefRisk, ParamsValidation) {
  RiskParams p;
  EXPECT_DOUBLE_EQ(p.beta_all, 0.85);
  EXPECT_DOUBLE_EQ(p.beta_most_likely, 0.85);
  EXPECT_DOUBLE_EQ(p.gamma, 0.5);
  EXPECT_DOUBLE_EQ(p.alpha, 0.2);
  EXPECT_TRUE(p.validate().ok());
  RiskParams bad{1.0, -0.1, 1.5, 0.0};
  auto s = bad.validate();
  expect_error_contains(s, "beta_all=1 must be in [0, 1)");
  expect_error_contains(s, "beta_most_likely=-0.1");
  expect_error_contains(s, "gamma=1.5 must be in (0, 1)");
  expect_error_contains(s, "alpha=0 must be in (0, 1)");
  expect_error_contains(compute_risk(opinion({0.4, 0.1}, 0.5), RiskMethod::all, bad), "gamma=1.5");
  MassOptions o;
  o.allow_empty_set = true;
  expect_error_contains(compute_risk(*MassFunction::create(2, {{0, 0.5}, {A, 0.5}}, o), RiskMethod::all),
                        "not an opinion: mass 0.5 on the empty set");
}

TEST(BeliefRisk, PaperExampleAllMethods) {
  const auto w = opinion({0.4, 0.1}, 0.5);
  auto check = [&](RiskMethod m, std::vector<double> beta, std::vector<double> scale,
                   std::vector<bool> active) {
    SCOPED_TRACE(std::string(to_string(m)));
    auto r = compute_risk(w, m);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->size(), 2u);
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR((*r)[i].beta, beta[i], 1e-6) << i;
      EXPECT_NEAR((*r)[i].scale, scale[i], 1e-6) << i;
      EXPECT_EQ((*r)[i].active, active[i]) << i;
    }
  };
  check(RiskMethod::most_likely, {0.85, 0.0}, {1, 1}, {true, false});
  check(RiskMethod::all, {0.85, 0.85}, {1, 1}, {true, true});
  check(RiskMethod::probability, {0.8, 0.2}, {1, 1}, {true, true});
  check(RiskMethod::inverse_plausibility, {0.6, 0.4}, {1, 1}, {true, true});
  check(RiskMethod::tightening, {0.4, 0.1}, {0.680395, 0.561231}, {true, true});
}

TEST(BeliefRisk, CustomParamsAndEdgeCases) {
  RiskParams p;
  p.beta_all = 0.9;
  p.beta_most_likely = 0.7;
  auto w = opinion({0.1, 0.3, 0.2}, 0.4);
  auto ml = *compute_risk(w, RiskMethod::most_likely, p);
  EXPECT_FALSE(ml[0].active);
  EXPECT_TRUE(ml[1].active);
  EXPECT_DOUBLE_EQ(ml[1].beta, 0.7);
  EXPECT_FALSE(ml[2].active);
  EXPECT_DOUBLE_EQ(compute_risk(w, RiskMethod::all, p)->at(2).beta, 0.9);
  // Total ignorance: eq. (9) uniform, most_likely takes the lowest index; IP uniform; CT tightens
  // fully (μ = Pl = 1 → γ) with β = b = 0.
  auto vac = MassFunction::vacuous(3);
  auto mlv = *compute_risk(vac, RiskMethod::most_likely);
  EXPECT_TRUE(mlv[0].active);
  EXPECT_FALSE(mlv[1].active);
  // (Results are kept in variables: a range-for over *temporary would dangle.)
  const auto prob = compute_risk(vac, RiskMethod::probability).value();
  for (const auto& c : prob) EXPECT_NEAR(c.beta, 1.0 / 3, 1e-15);
  const auto ipv = compute_risk(vac, RiskMethod::inverse_plausibility).value();
  for (const auto& c : ipv) EXPECT_NEAR(c.beta, 1.0 / 3, 1e-15);
  const auto ct = compute_risk(vac, RiskMethod::tightening).value();
  for (const auto& c : ct) {
    EXPECT_TRUE(c.active);
    EXPECT_DOUBLE_EQ(c.beta, 0.0);
    EXPECT_NEAR(c.scale, 0.5, 1e-15);
  }
  // A dogmatic opinion: candidates below α are ignored by CT, the others untouched.
  auto dog = *compute_risk(opinion({0.9, 0.1}, 0.0), RiskMethod::tightening);
  EXPECT_TRUE(dog[0].active);
  EXPECT_DOUBLE_EQ(dog[0].beta, 0.9);
  EXPECT_DOUBLE_EQ(dog[0].scale, 1.0);
  EXPECT_FALSE(dog[1].active);
  EXPECT_DOUBLE_EQ(dog[1].scale, 1.0);
  // Unions count in Pl: {ab: .8, c: .2}: Pl = [.8, .8, .2] → c at α exactly: factor 1.
  auto un = *compute_risk(mf(3, {{AB, 0.8}, {C, 0.2}}), RiskMethod::tightening);
  EXPECT_DOUBLE_EQ(un[0].beta, 0.0);
  EXPECT_DOUBLE_EQ(un[0].scale, 1.0);  // μ = 0
  EXPECT_DOUBLE_EQ(un[2].scale, 1.0);
  EXPECT_DOUBLE_EQ(un[2].beta, 0.2);
}

TEST(BeliefRisk, RandomOpinionsGiveValidParameters) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const int m = 2 + static_cast<int>(rng() % 5);
    std::vector<FocalEntry> e;
    double s = 0;
    for (int j = 0; j < 4; ++j) {
      FocalSet f = 0;
      while (f == 0) f = static_cast<FocalSet>(rng()) & full_set(m);
      e.push_back({f, u01(rng)});
      s += e.back().mass;
    }
    for (auto& x : e) x.mass /= s;
    auto w = *MassFunction::create(m, e);
    for (RiskMethod method : all_risk_methods()) {
      auto r = compute_risk(w, method);
      ASSERT_TRUE(r.ok()) << r.error().message;
      ASSERT_EQ(static_cast<int>(r->size()), m);
      int active = 0;
      for (const auto& c : *r) {
        ASSERT_GE(c.beta, 0.0);
        ASSERT_LE(c.beta, 1.0);
        ASSERT_GT(c.scale, 0.0);
        ASSERT_TRUE(std::isfinite(c.scale));
        active += c.active;
      }
      if (method == RiskMethod::most_likely) {
        ASSERT_EQ(active, 1);
      }
    }
  }
}

// Frames above 12 candidates accumulate by sort-merge instead of a dense array: same answers.
TEST(BeliefCombination, LargeFramesGiveTheSameAnswers) {
  for (int m : {3, 12, 13, 16}) {
    SCOPED_TRACE("M=" + std::to_string(m));
    const FocalSet full = full_set(m);
    const FocalSet top = singleton(m - 1);
    auto a = mf(m, {{A, 0.5}, {full, 0.5}});
    auto b = mf(m, {{top, 0.3}, {A | top, 0.2}, {full, 0.5}});
    const MassFunction in[] = {a, b};
    auto c = conjunctive(in);
    ASSERT_TRUE(c.ok());
    EXPECT_NEAR(c->conflict, 0.15, 1e-15);
    EXPECT_NEAR(c->masses.mass(A), 0.25 + 0.1, 1e-15);
    EXPECT_NEAR(c->masses.mass(top), 0.15, 1e-15);
    EXPECT_NEAR(c->masses.mass(A | top), 0.1, 1e-15);
    EXPECT_NEAR(c->masses.uncertainty(), 0.25, 1e-15);
    EXPECT_EQ(c->masses.focal().size(), 5u);
    auto d = disjunctive(in);
    ASSERT_TRUE(d.ok());
    EXPECT_NEAR(d->masses.mass(A | top), 0.25, 1e-15);
    EXPECT_NEAR(d->masses.uncertainty(), 0.75, 1e-15);
    auto ip = inverse_plausibility(c->masses.mass(kEmptySet) > 0 ? dempster(in)->masses : c->masses);
    ASSERT_TRUE(ip.ok());
    double s = 0;
    for (double x : *ip) s += x;
    EXPECT_NEAR(s, 1.0, 1e-12);
  }
}

TEST(IgnoranceRisk, EveryCandidateActiveAtHighBetaOrTheTighteningMaximum) {
  RiskParams p;
  p.beta_all = 0.8;
  p.beta_most_likely = 0.9;
  p.gamma = 0.5;
  for (RiskMethod m : {RiskMethod::most_likely, RiskMethod::all, RiskMethod::probability,
                       RiskMethod::inverse_plausibility}) {
    auto r = ignorance_risk(3, m, p);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->size(), 3u);
    for (const auto& c : r.value()) {
      EXPECT_TRUE(c.active) << to_string(m);
      EXPECT_EQ(c.beta, 0.9) << to_string(m);
      EXPECT_EQ(c.scale, 1.0) << to_string(m);
    }
  }
  // Tightening: total ignorance (Pl = μ = 1) gives λ = 1, the strongest factor γ.
  auto t = ignorance_risk(2, RiskMethod::tightening, p);
  ASSERT_TRUE(t.ok()) << t.error().message;
  for (const auto& c : t.value()) {
    EXPECT_TRUE(c.active);
    EXPECT_DOUBLE_EQ(c.scale, 0.5);
  }
  expect_error_contains(ignorance_risk(0, RiskMethod::all, p), "frame_size=0");
  RiskParams bad;
  bad.gamma = 1.5;
  expect_error_contains(ignorance_risk(2, RiskMethod::all, bad), "gamma=1.5");
}
