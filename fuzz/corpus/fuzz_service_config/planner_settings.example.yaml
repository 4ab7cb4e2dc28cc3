# Planner settings (planner::PlannerConfig, libs/planner/include/bftsmpc/planner/config.hpp).
# Every key is listed with its default; every key is optional (an absent key keeps the default),
# unknown, duplicate and empty keys are errors. Format: docs/planner.md, "Settings file".
# Loaded by planner::load_planner_config(path) (libs/planner/include/bftsmpc/planner/config_yaml.hpp).

# --- model and horizon (paper §IV) ---
sample_time_s: 0.2                # T [s], > 0
horizon_steps: 8                  # N, in [1, 100]

# --- cost (10): J = |dxi_N|_P^2 + sum_k |dxi_k|_Q^2 + |u_k|_R^2 + |u_k - u_{k-1}|_S^2 ---
q_diag: [0.0, 1.0, 1.0, 1.0]      # Q on [x, v_x, y, v_y], each >= 0
p_diag: [0.0, 1.0, 1.0, 1.0]      # P (terminal), each >= 0
r_diag: [0.1, 0.1]                # R on [a_x, a_y], each > 0
s_diag: [0.1, 10.0]               # S on input changes, each >= 0

# --- default reference (not in the paper: highway defaults) ---
v_ref_mps: 30.0                   # reference longitudinal speed [m/s]
lane_centre_y_m: 1.75             # y of the reference lane [m]
lane_centres_m: [1.75, 5.25, 8.75]  # lanes of the road [m]

# --- state bounds on the EV centre, k = 1..N (each min < max) ---
y_min_m: 1.0
y_max_m: 9.5
vx_min_mps: 0.0
vx_max_mps: 40.0
vy_min_mps: -3.0                  # <= 0
vy_max_mps: 3.0                   # >= 0

# --- input bounds [m/s^2] (each min < max) ---
ax_min_mps2: -9.0                 # <= 0 (braking must be possible)
ax_max_mps2: 5.0                  # >= 0
ay_min_mps2: -4.0                 # <= 0
ay_max_mps2: 4.0                  # >= 0

# --- collision avoidance ---
ev_length_m: 5.0                  # > 0
ev_width_m: 2.0                   # > 0
size_law: confidence_region       # confidence_region | linearized_gaussian
footprint_enclosing_factor: 1.4142135623730951  # sqrt(2): the ellipse encloses the rectangle, >= 1
beta_cap: 0.99                    # beta is capped to this, in (0, 1)
beta_min_linearized: 0.001        # linearized_gaussian without the floor below: candidates below this beta dropped, in (0, 0.5)
linearized_keep_footprint: true   # linearized_gaussian: margin max(Phi^-1(beta), 0) * spread, no plan enters a footprint
slack_penalty: 10000.0            # rho of the L1 collision slack, > 0
violation_tolerance: 0.001        # a plan meets the constraints if every slack <= this, > 0
prune_unreachable: true           # drop rows the EV cannot reach (exact)

# --- degraded steps ---
degraded_choice: fail_safe        # fail_safe | soft_optimum | collision_outcome
contact_margin_m: 0.3             # collision_outcome contact check: margin [m], >= 0
contact_sigma: 0.5                # ... plus this many prediction std devs, >= 0
contact_horizon_s: 0.8            # ... up to this horizon [s], in (0, 60]
contact_substeps: 4               # contact samples per control interval (both checks), in [1, 100]
contact_speed_tie_mps: 0.5        # contact speeds closer than this tie (both checks) [m/s], >= 0
failsafe_margin_m: 0.3            # fail_safe contact check over the horizon: margin [m], >= 0
failsafe_sigma: 0.0               # ... plus this many prediction std devs, >= 0

# --- multistart ---
initial_guesses: [shifted, lane_keeping, braking, swing_left, swing_right]  # non-empty, no duplicates
braking_guess_ax_mps2: -6.0       # braking guess deceleration, < 0 and >= ax_min_mps2
guess_screening_factor: .inf      # solve a guess only if its rollout score < factor * best; .inf: all, > 0
multistart: probe_then_ipopt      # probe_then_ipopt | ipopt_every_guess
probe_polish_count: 1             # probed basins Ipopt polishes, >= 1
probe_improvement: 0.001          # polish only if the probe beats (1 - this) * shifted cost, in [0, 1)
probe_polish_mu_init: 0.01        # barrier parameter of a polish solve, in (0, 1]

# --- solver ---
formulation: automatic            # single_shooting | multiple_shooting | automatic
linear_solver: automatic          # mumps | eigen_ldlt | automatic
max_iterations: 60                # Ipopt max_iter per guess, >= 1
max_cpu_time_s: 0.05              # Ipopt wall-time limit per solve [s], > 0
step_time_budget_s: 0.1           # wall-time budget of one plan() step [s], > 0
deadline_in_solver: true          # stop a running Ipopt solve at the step deadline (intermediate_callback)
tolerance: 1.0e-6                 # Ipopt tol, > 0
