# Safety battery: a pedestrian stepping out from the kerb (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: pedestrian_stepping_out
description: >-
  Urban two-lane road, right-hand traffic. The EV drives at 10 m/s on the eastbound lane; a
  pedestrian stands on the pavement (y -4 m, kerb at -3.5 m) 30 m ahead and steps out at t = 1.5 s,
  crossing the road at up to 1.4 m/s. The EV is then 15 m before the crossing point: full braking
  stops in 5.6 m, keeping the keep-out ellipse (4.24 m) needs 10.8 m at 4.6 m/s^2.
seed: 1
simulation:
  step_s: 0.2
  steps: 40
road:
  lanes:
    - {name: eastbound, centre_y_m: -1.75}
    - {name: westbound, centre_y_m: 1.75}
  markings:
    - {style: solid, points: [[-60, -3.5], [120, -3.5]]}
    - {style: dashed, points: [[-60, 0.0], [120, 0.0]]}
    - {style: solid, points: [[-60, 3.5], [120, 3.5]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 10.0, y_m: -1.75, vy_mps: 0.0}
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
  - id: PED
    type: pedestrian
    length_m: 1.0
    width_m: 1.0
    initial_state: {x_m: 30.0, y_m: -4.0, speed_mps: 0.0}
    candidates:
      - {name: wait, anchor: path, speed_mps: 0.0, path: [[-100, -4.0], [1000, -4.0]]}
      - {name: cross, anchor: path, speed_mps: 1.4, path: [[30.0, -4.0], [30.0, 8.0]]}
    behaviour:
      - {from_s: 0.0, candidate: wait}
      - {from_s: 1.5, candidate: cross}
    motion_noise_std_mps2: [0.1, 0.05]
evidence:
  time_update: false
  sources:
    - name: intention_estimate
      kind: scripted
      mass_noise_std: 0.06
      profiles:
        - tp: PED
          keyframes:
            - {t_s: 0.0, masses: {wait: 0.45, cross: 0.15}, uncertainty: 0.40}
            - {t_s: 1.5, masses: {wait: 0.30, cross: 0.30}, uncertainty: 0.40}
            - {t_s: 2.5, masses: {wait: 0.05, cross: 0.85}, uncertainty: 0.10}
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
