#include <gtest/gtest.h>

#include "bftsmpc/common/check.hpp"
#include "bftsmpc/common/result.hpp"
#include "bftsmpc/common/stats.hpp"

#include <vector>

using namespace bftsmpc;

TEST(Result, HoldsValueOrError) {
  Result<int> a = 3;
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(*a, 3);
  Result<int> b = make_error("bad value -1");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().message, "bad value -1");
  EXPECT_THROW((void)b.value(), std::logic_error);
}

TEST(Check, ThrowsWithValues) {
  int n = -2;
  try {
    BFTSMPC_CHECK(n > 0, "n=" << n);
    FAIL() << "check did not throw";
  } catch (const InternalError& e) {
    EXPECT_NE(std::string(e.what()).find("n=-2"), std::string::npos) << e.what();
  }
}

TEST(Stats, MedianAndP99) {
  std::vector<double> xs;
  for (int i = 1; i <= 101; ++i) xs.push_back(i);
  auto s = summarize(xs);
  EXPECT_DOUBLE_EQ(s.median, 51.0);
  EXPECT_DOUBLE_EQ(s.max, 101.0);
  EXPECT_DOUBLE_EQ(s.p99, 100.0);
}

TEST(Result, DerefOfTemporaryDoesNotDangle) {
  auto make = [] { return Result<std::vector<int>>(std::vector<int>{1, 2, 3}); };
  int sum = 0;
  for (int x : *make()) sum += x;
  EXPECT_EQ(sum, 6);
}
