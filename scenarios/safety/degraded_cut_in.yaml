# Safety battery: degraded case (a), a cut-in 8 m ahead with both adjacent lanes blocked (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: degraded_cut_in
description: >-
  The closed loop of the planner's isolated degraded case (a) (libs/planner/tests/
  test_degraded_safety.cpp): the EV at 25 m/s on the middle lane, both adjacent lanes blocked by
  vehicles level with, 8 m ahead of and 8 m behind it at 25 m/s, and CUT already half in the EV's
  lane (y 6.2 m, moving in) 8 m ahead. Unlike the isolated case (10 m/s, contact unavoidable) CUT
  drives at 20 m/s: full braking closes 1.4 m of the 3 m bumper gap (no contact), but the keep-out
  ellipse (7.07 m) cannot be kept: the first steps are degraded by construction.
seed: 1
simulation:
  step_s: 0.2
  steps: 25
road:
  lanes:
    - {name: right, centre_y_m: 1.75}
    - {name: middle, centre_y_m: 5.25}
    - {name: left, centre_y_m: 8.75}
  markings:
    - {style: solid, points: [[-40, 0.0], [400, 0.0]]}
    - {style: dashed, points: [[-40, 3.5], [400, 3.5]]}
    - {style: dashed, points: [[-40, 7.0], [400, 7.0]]}
    - {style: solid, points: [[-40, 10.5], [400, 10.5]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 25.0, y_m: 5.25, vy_mps: 0.0}
  v_ref_mps: 25.0
  reference_lane: middle
  limits:
    y_m: [1.0, 9.5]
    vx_mps: [0.0, 40.0]
    vy_mps: [-3.0, 3.0]
    ax_mps2: [-9.0, 5.0]
    ay_mps2: [-4.0, 4.0]
tp_model:
  speed_gain_per_s: 0.55
  lateral_gain_per_s2: 0.63
  lateral_damping_per_s: 1.15
observation:
  position_std_m: 0.1
  velocity_std_mps: 0.1
traffic_participants:
  - id: CUT
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 8.0, y_m: 6.2, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 8.75], [1000, 8.75]]}
      # CUT starts on this path at (8, 6.2): 1.0 m/s lateral towards the middle lane at 20 m/s.
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 6.2], [8.0, 6.2], [27.0, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: change}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: R_LEVEL
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 0.0, y_m: 1.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: R_BEHIND
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: -8.0, y_m: 1.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: R_AHEAD
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 8.0, y_m: 1.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: L_LEVEL
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 0.0, y_m: 8.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 8.75], [1000, 8.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: L_BEHIND
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: -8.0, y_m: 8.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 8.75], [1000, 8.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: L_AHEAD
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 8.0, y_m: 8.75, speed_mps: 25.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 25.0, path: [[-100, 8.75], [1000, 8.75]]}
      - {name: change, anchor: measured, speed_mps: 25.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
evidence:
  time_update: false
  sources:
    - name: intention_estimate
      kind: scripted
      mass_noise_std: 0.06
      profiles:
        - tp: CUT
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.10, change: 0.80}, uncertainty: 0.10}
        - tp: R_LEVEL
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: R_BEHIND
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: R_AHEAD
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: L_LEVEL
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: L_BEHIND
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: L_AHEAD
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
method:
  beta_most_likely: 0.85
  beta_all: 0.85
  gamma: 0.5
  alpha: 0.2
planner:
  size_law: linearized_gaussian
  footprint_factor: 1.41421356
  beta_cap: 0.99
  horizon_steps: 8
