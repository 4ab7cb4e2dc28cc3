# Safety battery: a cyclist crossing at an unsignalised junction (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: cyclist_unsignalised_junction
description: >-
  Unsignalised junction of two urban roads, right-hand traffic, no priority for the EV. The EV
  comes from the left at 10 m/s, 40 m before the junction; a cyclist comes from below at 4.5 m/s
  on the right edge of the northbound lane and rides straight across (it could turn right into the
  EV's road). Had the EV kept its speed the two would meet in the junction at t = 4.0-4.6 s. The
  EV can wait (arrive at x = -1.5 m no earlier than 5.1 s: 7.5 m/s on average) or pass first
  (12.1 m/s on average); full braking from 10 m/s stops in 5.6 m.
seed: 1
simulation:
  step_s: 0.2
  steps: 40
road:
  lanes:
    - {name: eastbound, centre_y_m: -1.75}
    - {name: westbound, centre_y_m: 1.75}
  markings:
    - {style: solid, points: [[-60, -3.5], [-3.5, -3.5], [-3.5, -40]]}
    - {style: solid, points: [[-60, 3.5], [-3.5, 3.5], [-3.5, 40]]}
    - {style: solid, points: [[120, -3.5], [3.5, -3.5], [3.5, -40]]}
    - {style: solid, points: [[120, 3.5], [3.5, 3.5], [3.5, 40]]}
    - {style: dashed, points: [[-60, 0.0], [-3.5, 0.0]]}
    - {style: dashed, points: [[3.5, 0.0], [120, 0.0]]}
    - {style: dashed, points: [[0.0, -40], [0.0, -3.5]]}
    - {style: dashed, points: [[0.0, 3.5], [0.0, 40]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: -40.0, vx_mps: 10.0, y_m: -1.75, vy_mps: 0.0}
  v_ref_mps: 10.0
  reference_lane: eastbound
  limits:
    y_m: [-2.5, 1.0]
    vx_mps: [0.0, 13.9]
    vy_mps: [-2.0, 2.0]
    ax_mps2: [-9.0, 5.0]
    ay_mps2: [-3.0, 3.0]
tp_model:
  speed_gain_per_s: 0.55
  lateral_gain_per_s2: 0.63
  lateral_damping_per_s: 1.15
observation:
  position_std_m: 0.1
  velocity_std_mps: 0.1
traffic_participants:
  - id: CYCLIST
    type: cyclist
    length_m: 2.0
    width_m: 1.0
    initial_state: {x_m: 2.75, y_m: -22.0, speed_mps: 4.5}
    candidates:
      - {name: straight, anchor: progress, speed_mps: 4.5, path: [[2.75, -40.0], [2.75, 40.0]]}
      - {name: right, anchor: progress, speed_mps: 4.5, path: [[2.75, -40.0], [2.75, -6.0], [2.86, -5.16], [3.19, -4.38], [3.7, -3.7], [4.37, -3.19], [5.16, -2.86], [6.0, -2.75], [120.0, -2.75]]}
    behaviour:
      - {from_s: 0.0, candidate: straight}
    motion_noise_std_mps2: [0.2, 0.1]
evidence:
  time_update: false
  sources:
    - name: intention_estimate
      kind: scripted
      mass_noise_std: 0.06
      profiles:
        - tp: CYCLIST
          keyframes:
            - {t_s: 0.0, masses: {straight: 0.30, right: 0.25}, uncertainty: 0.45}
            - {t_s: 3.0, masses: {straight: 0.85, right: 0.05}, uncertainty: 0.10}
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
