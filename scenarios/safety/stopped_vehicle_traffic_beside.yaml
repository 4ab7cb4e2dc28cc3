# Safety battery: a stopped vehicle in the EV's lane with traffic beside the EV (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: stopped_vehicle_traffic_beside
description: >-
  Two-lane road. The EV drives at 20 m/s on the right lane; a broken-down vehicle stands in that
  lane 90 m ahead. Three vehicles drive on the left lane at 20 m/s beside the EV (level, 15 m
  ahead, 15 m behind), so the EV cannot change lanes until they have passed: it must brake.
  Full braking from 20 m/s stops in 22.2 m; the obstacle enters the 1.6 s horizon 32 m + 7.1 m
  ahead, leaving 32 m to stop (6.3 m/s^2 needed).
seed: 1
simulation:
  step_s: 0.2
  steps: 40
road:
  lanes:
    - {name: right, centre_y_m: 1.75}
    - {name: left, centre_y_m: 5.25}
  markings:
    - {style: solid, points: [[-40, 0.0], [300, 0.0]]}
    - {style: dashed, points: [[-40, 3.5], [300, 3.5]]}
    - {style: solid, points: [[-40, 7.0], [300, 7.0]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 20.0, y_m: 1.75, vy_mps: 0.0}
  v_ref_mps: 20.0
  reference_lane: right
  limits:
    y_m: [1.0, 6.0]
    vx_mps: [0.0, 30.0]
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
  - id: STOPPED
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 90.0, y_m: 1.75, speed_mps: 0.0}
    candidates:
      - {name: stand, anchor: path, speed_mps: 0.0, path: [[-100, 1.75], [1000, 1.75]]}
    behaviour:
      - {from_s: 0.0, candidate: stand}
    motion_noise_std_mps2: [0.0, 0.0]
  - id: BESIDE
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 0.0, y_m: 5.25, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 5.25], [1000, 5.25]]}
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 1.75], [1000, 1.75]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: AHEAD
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 15.0, y_m: 5.25, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 5.25], [1000, 5.25]]}
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 1.75], [1000, 1.75]]}
    behaviour:
      - {from_s: 0.0, candidate: keep}
    motion_noise_std_mps2: [0.3, 0.1]
  - id: BEHIND
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: -15.0, y_m: 5.25, speed_mps: 20.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 20.0, path: [[-100, 5.25], [1000, 5.25]]}
      - {name: change, anchor: measured, speed_mps: 20.0, path: [[-100, 1.75], [1000, 1.75]]}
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
        - tp: STOPPED
          keyframes:
            - {t_s: 0.0, masses: {stand: 0.90}, uncertainty: 0.10}
        - tp: BESIDE
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: AHEAD
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.80, change: 0.05}, uncertainty: 0.15}
        - tp: BEHIND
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
