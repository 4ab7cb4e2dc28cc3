# A small valid scenario: the base of the bad-file fixtures next to it.
name: minimal
description: one lane-keeping TP ahead of the EV
seed: 7
simulation:
  step_s: 0.2
  steps: 10
road:
  lanes:
    - {name: right, centre_y_m: 1.75}
    - {name: left, centre_y_m: 5.25}
  markings:
    - {style: solid, points: [[0, 0], [100, 0]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 20.0, y_m: 1.75, vy_mps: 0.0}
  v_ref_mps: 25.0
  reference_lane: right
  limits:
    y_m: [1.0, 6.0]
    vx_mps: [0.0, 40.0]
    vy_mps: [-3.0, 3.0]
    ax_mps2: [-9.0, 5.0]
    ay_mps2: [-4.0, 4.0]
tp_model:
  speed_gain_per_s: 0.55
  lateral_gain_per_s2: 0.63
  lateral_damping_per_s: 1.15
observation:
  position_std_m: 0.0
  velocity_std_mps: 0.0
traffic_participants:
  - id: TP1
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 60.0, y_m: 1.75, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 5.25], [1000, 5.25]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.0, 0.0]
evidence:
  time_update: false
  sources:
    - name: profile
      kind: scripted
      mass_noise_std: 0.0
      profiles:
        - tp: TP1
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.4, change: 0.1}, uncertainty: 0.5}
            - {t_s: 1.0, masses: {keep: 0.8, change: 0.1}, uncertainty: 0.1}
method:
  beta_most_likely: 0.85
  beta_all: 0.85
  gamma: 0.5
  alpha: 0.2
planner:
  size_law: confidence_region
  footprint_factor: 1.41421356
  beta_cap: 0.99
  horizon_steps: 8
  degraded_choice: collision_outcome
