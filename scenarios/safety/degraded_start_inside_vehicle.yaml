# Safety battery: degraded case (c), a vehicle inside the keep-out ellipse at the start (issue 11).
# Numbers and reasons: docs/scenarios.md, "Safety battery".
name: degraded_start_inside_vehicle
description: >-
  The closed loop of the planner's isolated degraded case (c), vehicle: the EV at 18 m/s on the
  right lane of a two-lane road, a vehicle 7 m ahead of it (centre to centre, a 2 m bumper gap) at
  15 m/s, inside the keep-out ellipse (7.07 m). The isolated case has it 3 m ahead at 15 m/s with
  the EV at 20 m/s, where the footprints already overlap. Full braking closes 0.5 m of the 2 m gap;
  the left lane is free.
seed: 1
simulation:
  step_s: 0.2
  steps: 25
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
  initial_state: {x_m: 0.0, vx_mps: 18.0, y_m: 1.75, vy_mps: 0.0}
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
  - id: FRONT
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 7.0, y_m: 1.75, speed_mps: 15.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 15.0, path: [[-100, 1.75], [1000, 1.75]]}
      - {name: change, anchor: measured, speed_mps: 15.0, path: [[-100, 5.25], [1000, 5.25]]}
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
        - tp: FRONT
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
