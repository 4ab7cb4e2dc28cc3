#pragma once
// Test helpers: fill any generated message with seeded random content (every field, nested
// structs and sequences included) and print it, both through msg::visit_fields, so the tests
// follow the IDL automatically when a field is added.

#include <array>
#include <concepts>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "bftsmpc/msg/messages.hpp"

namespace bftsmpc::transport::testing {

template <typename S>
concept Visitable = requires(S& s) { msg::visit_fields(s, [](std::string_view, auto&) {}); };

struct Filler {
  std::mt19937_64& rng;
  /// Sequences get min_len..min_len+3 elements.
  size_t min_len = 0;

  template <typename F>
  void operator()(std::string_view, F& f) {
    fill(f);
  }
  void fill(bool& b) { b = (rng() & 1u) != 0; }
  template <std::integral I>
    requires(!std::same_as<I, bool>)
  void fill(I& i) {
    i = static_cast<I>(rng());
  }
  void fill(double& d) {
    // Mix of magnitudes and signs, including values that do not survive a float round trip.
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double scale[] = {1e-300, 1e-6, 1.0, 1e3, 1e300};
    d = u(rng) * scale[rng() % 5];
  }
  void fill(std::string& s) {
    const size_t n = 1 + rng() % 24;
    s.clear();
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(' ' + rng() % 95));  // printable ASCII
  }
  template <typename T, size_t N>
  void fill(std::array<T, N>& a) {
    for (auto& x : a) fill(x);
  }
  template <typename T>
  void fill(std::vector<T>& v) {
    v.resize(min_len + rng() % 4);
    for (auto& x : v) fill(x);
  }
  template <Visitable S>
  void fill(S& s) {
    msg::visit_fields(s, *this);
  }
};

template <typename T>
T random_sample(uint64_t seed, size_t min_len = 0) {
  std::mt19937_64 rng(seed);
  T t{};
  Filler f{rng, min_len};
  f.fill(t);
  return t;
}

struct Printer {
  std::ostringstream& os;
  template <typename F>
  void operator()(std::string_view name, const F& f) {
    os << name << "=";
    print(f);
    os << " ";
  }
  void print(bool b) { os << (b ? "true" : "false"); }
  template <typename N>
    requires std::is_arithmetic_v<N>
  void print(N n) {
    if constexpr (sizeof(N) == 1)
      os << static_cast<int>(n);
    else
      os << n;
  }
  void print(const std::string& s) { os << '"' << s << '"'; }
  template <typename T, size_t N>
  void print(const std::array<T, N>& a) {
    os << "[";
    for (const auto& x : a) print(x), os << ",";
    os << "]";
  }
  template <typename T>
  void print(const std::vector<T>& v) {
    os << "[";
    for (const auto& x : v) print(x), os << ",";
    os << "]";
  }
  template <Visitable S>
  void print(const S& s) {
    os << "{ ";
    msg::visit_fields(s, *this);
    os << "}";
  }
};

template <Visitable S>
std::string to_text(const S& s) {
  std::ostringstream os;
  os.precision(17);
  Printer p{os};
  p.print(s);
  return os.str();
}

}  // namespace bftsmpc::transport::testing
