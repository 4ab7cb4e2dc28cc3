// Shared fixture of the planner's OCP-level tests: a highway-like problem without collision
// rows (the EV at 27 m/s, a reference at 30 m/s in the middle of its lane, the planner's input
// bounds, a terminal weight P that differs from Q). Each test adds its state bounds and rows.
#pragma once

#include "ocp.hpp"

namespace bftsmpc::planner::internal::test {

inline OcpData highway_like_ocp(int n) {
  OcpData d;
  d.n = n;
  d.t = 0.2;
  d.xi0 = Eigen::Vector4d(0.0, 27.0, 2.0, 0.3);
  d.u_prev = Eigen::Vector2d(0.4, -0.2);
  d.ref = Eigen::Vector4d(0.0, 30.0, 1.75, 0.0);
  d.q = Eigen::Vector4d(0.0, 1.0, 1.0, 1.0);
  d.p = Eigen::Vector4d(0.5, 2.0, 1.5, 1.0);  // different from Q to exercise the terminal term
  d.r = Eigen::Vector2d(0.1, 0.2);
  d.s = Eigen::Vector2d(0.1, 10.0);
  d.u_lo = Eigen::Vector2d(-9, -4);
  d.u_hi = Eigen::Vector2d(5, 4);
  return d;
}

}  // namespace bftsmpc::planner::internal::test
