# tests/services: the highway scenario with a second, measurement source about both TPs (fusion of two sources).
# The paper's highway scenario (section IV-A[, Fig. 1-3). Every number and its reason:
# docs/scenarios.md, "highway".
name: highway_two_sources
description: >-
  3-lane highway. The EV starts on the right lane behind the slower TP1; TP2 drives on the left
  lane and cuts into the middle lane from t = 4 s. Both TPs have the candidates keep-lane and
  change-to-middle. TP2's intention is unclear at first and becomes clear shortly after 6 s;
  TP1 keeps its lane and is judged to do so.
seed: 1
simulation:
  step_s: 0.2
  steps: 75
road:
  lanes:
    - {name: right, centre_y_m: 1.75}
    - {name: middle, centre_y_m: 5.25}
    - {name: left, centre_y_m: 8.75}
  markings:
    - {style: solid, points: [[-20, 0.0], [700, 0.0]]}
    - {style: dashed, points: [[-20, 3.5], [700, 3.5]]}
    - {style: dashed, points: [[-20, 7.0], [700, 7.0]]}
    - {style: solid, points: [[-20, 10.5], [700, 10.5]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 27.0, y_m: 1.75, vy_mps: 0.0}
  v_ref_mps: 30.0
  reference_lane: right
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
  - id: TP1
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 40.0, y_m: 1.75, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: TP2
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 15.0, y_m: 8.75, speed_mps: 27.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 27.0, path: [[-100, 8.75], [1000, 8.75]]}
      - {name: change, anchor: measured, speed_mps: 27.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
      - {from_s: 4.0, candidafootprint_factor:te: change}
    motion_noise_std_mps2: [0.3, 0.1]
evidence:
  time_update: true
  sources:
    - name: intention_estimate
      kind: scripted
      mass_noise_std: 0.06
      profiles:
        - tp: TP1
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.55, change: 0.10}, uncertainty: 0.35}
            - {t_s: 3.0, masses: {keep: 0.86, change: 0.04}, uncertainty: 0.10}
        - tp: TP2
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.40, change: 0.15}, uncertainty: 0.45}
            - {t_s: 5.6, masses: {keep: 0.35, change: 0.20}, uncertainty: 0.45}
            - {t_s: 7.0, masses: {keep: 0.05, change: 0.85}, uncertainty: 0.10}
    - name: radar
      kind: measurement
      tps: [TP1, TP2]
      position_noise_std_m: 0.3
      likelihood_std_m: 1.0
      discount_rate: 0.1
      perturbation: {gain: 0.02, window_steps: 10}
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
