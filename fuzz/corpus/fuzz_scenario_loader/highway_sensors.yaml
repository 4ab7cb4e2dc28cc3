# The highway of highway.yaml with beliefs from simulated sensors instead of a scripted profile:
# two measurement sources per TP, likelihood beliefs, perturbation uncertainty, CBF + conflict,
# WBF time update (docs/maths.md §2). Numbers and reasons: docs/scenarios.md, "highway_sensors".
name: highway_sensors
description: >-
  highway.yaml's traffic, with each TP's opinion built from two noisy position sensors (camera,
  radar) instead of the paper's scripted belief profile.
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
      - {from_s: 4.0, candidate: change}
    motion_noise_std_mps2: [0.3, 0.1]
evidence:
  time_update: true
  sources:
    - name: camera
      kind: measurement
      tps: [TP1, TP2]
      position_noise_std_m: 0.3
      likelihood_std_m: 1.2
      discount_rate: 0.1
      perturbation: {gain: 0.3, window_steps: 10}
    - name: radar
      kind: measurement
      tps: [TP1, TP2]
      position_noise_std_m: 0.5
      likelihood_std_m: 1.5
      discount_rate: 0.2
      perturbation: {gain: 0.3, window_steps: 10}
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
