# Safety battery: degraded case (c), a pedestrian inside the keep-out ellipse at the start (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: degraded_start_inside_pedestrian
description: >-
  The closed loop of the planner's isolated degraded case (c), pedestrian: a pedestrian (0.6 x
  0.6 m) stands in the EV's lane 3.8 m ahead of the EV's centre, inside the keep-out ellipse
  (3.96 m), and walks off to the left from t = 1 s. The EV creeps at 3 m/s (the isolated case: 8
  m/s, 2 m ahead, contact unavoidable): full braking closes 0.5 m of the 1.0 m bumper gap.
seed: 1
simulation:
  step_s: 0.2
  steps: 30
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
  initial_state: {x_m: 0.0, vx_mps: 3.0, y_m: -1.75, vy_mps: 0.0}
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
    length_m: 0.6
    width_m: 0.6
    initial_state: {x_m: 3.8, y_m: -1.75, speed_mps: 0.0}
    candidates:
      - {name: stand, anchor: path, speed_mps: 0.0, path: [[-100, -1.75], [1000, -1.75]]}
      - {name: cross, anchor: path, speed_mps: 1.3, path: [[3.8, -1.75], [3.8, 8.0]]}
    behaviour:
      - {from_s: 0.0, candidate: stand}
      - {from_s: 1.0, candidate: cross}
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
            - {t_s: 0.0, masses: {stand: 0.60, cross: 0.30}, uncertainty: 0.10}
            - {t_s: 1.5, masses: {stand: 0.10, cross: 0.80}, uncertainty: 0.10}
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
