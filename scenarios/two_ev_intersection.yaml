# Two EVs through the paper's urban intersection (docs/scenarios.md "Several ego vehicles"): ev0
# as in intersection.yaml, ev1 following it on the eastbound lane 15 m behind. Both meet the
# same cyclists and pedestrian; each EV is a TP (candidates plan and deviates) for the other, so
# ev1 keeps clear of ev0 when ev0 brakes for the crossing traffic.
name: two_ev_intersection
description: >-
  The intersection scenario with a second EV, ev1, following ev0 on the eastbound lane, 15 m
  behind it at the same speed. The cyclists and the pedestrian behave as in intersection.
seed: 1
simulation:
  step_s: 0.2
  steps: 80
road:
  lanes:
    - {name: eastbound, centre_y_m: -1.75}
    - {name: westbound, centre_y_m: 1.75}
  markings:
    - {style: solid, points: [[-60, -3.5], [-3.5, -3.5], [-3.5, -40]]}
    - {style: solid, points: [[-60, 3.5], [-3.5, 3.5], [-3.5, 40]]}
    - {style: solid, points: [[80, -3.5], [3.5, -3.5], [3.5, -40]]}
    - {style: solid, points: [[80, 3.5], [3.5, 3.5], [3.5, 40]]}
    - {style: dashed, points: [[-60, 0.0], [-3.5, 0.0]]}
    - {style: dashed, points: [[3.5, 0.0], [80, 0.0]]}
    - {style: dashed, points: [[0.0, -40], [0.0, -3.5]]}
    - {style: dashed, points: [[0.0, 3.5], [0.0, 40]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: -45.0, vx_mps: 9.0, y_m: -1.75, vy_mps: 0.0}
  v_ref_mps: 10.0
  reference_lane: eastbound
  limits:
    y_m: [-2.5, 1.0]
    vx_mps: [0.0, 13.9]
    vy_mps: [-2.0, 2.0]
    ax_mps2: [-9.0, 5.0]
    ay_mps2: [-3.0, 3.0]
other_egos:
  plan_uncertainty: 0.1
  vehicles:
    - id: ev1
      length_m: 5.0
      width_m: 2.0
      initial_state: {x_m: -60.0, vx_mps: 9.0, y_m: -1.75, vy_mps: 0.0}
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
  - id: TP1
    type: cyclist
    length_m: 2.0
    width_m: 1.0
    initial_state: {x_m: 2.75, y_m: -18.0, speed_mps: 4.0}
    candidates:
      - {name: straight, anchor: progress, speed_mps: 4.0, path: [[2.75, -40.0], [2.75, 40.0]]}
      - name: right
        anchor: progress
        speed_mps: 4.0
        path: [[2.75, -40.0], [2.75, -6.0], [2.86, -5.16], [3.19, -4.38], [3.7, -3.7], [4.37, -3.19], [5.16, -2.86], [6.0, -2.75], [80.0, -2.75]]
      - {name: other_side, anchor: progress, speed_mps: 4.0, path: [[2.75, -40.0], [2.75, -5.0], [-2.75, 5.0], [-2.75, 40.0]]}
    behaviour:
      - {from_s: 0.0, candidate: right}
    motion_noise_std_mps2: [0.2, 0.1]
  - id: TP2
    type: cyclist
    length_m: 2.0
    width_m: 1.0
    initial_state: {x_m: -2.75, y_m: 26.0, speed_mps: 4.0}
    candidates:
      - {name: straight, anchor: progress, speed_mps: 4.0, path: [[-2.75, 40.0], [-2.75, -40.0]]}
      - name: right
        anchor: progress
        speed_mps: 4.0
        path: [[-2.75, 40.0], [-2.75, 6.0], [-2.86, 5.16], [-3.19, 4.38], [-3.7, 3.7], [-4.38, 3.19], [-5.16, 2.86], [-6.0, 2.75], [-80.0, 2.75]]
      - {name: other_side, anchor: progress, speed_mps: 4.0, path: [[-2.75, 40.0], [-2.75, 5.0], [2.75, -5.0], [2.75, -40.0]]}
    behaviour:
      - {from_s: 0.0, candidate: straight}
    motion_noise_std_mps2: [0.2, 0.1]
  - id: TP3
    type: pedestrian
    length_m: 1.0
    width_m: 1.0
    initial_state: {x_m: -9.0, y_m: -5.5, speed_mps: 0.5}
    candidates:
      - {name: cross_horizontal, anchor: progress, speed_mps: 1.3, path: [[-9.0, -5.5], [-9.0, 8.0]]}
      - {name: cross_vertical, anchor: progress, speed_mps: 1.3, path: [[-9.0, -5.5], [10.0, -5.5]]}
    behaviour:
      - {from_s: 0.0, candidate: cross_horizontal}
    motion_noise_std_mps2: [0.1, 0.05]
evidence:
  time_update: false
  sources:
    - name: intention_estimate
      kind: scripted
      mass_noise_std: 0.06
      profiles:
        - tp: TP1
          keyframes:
            - {t_s: 0.0, masses: {straight: 0.25, right: 0.20, other_side: 0.15}, uncertainty: 0.40}
            - {t_s: 2.5, masses: {straight: 0.25, right: 0.25, other_side: 0.10}, uncertainty: 0.40}
            - {t_s: 4.0, masses: {straight: 0.05, right: 0.85, other_side: 0.02}, uncertainty: 0.08}
        - tp: TP2
          keyframes:
            - {t_s: 0.0, masses: {straight: 0.20, right: 0.25, other_side: 0.15}, uncertainty: 0.40}
            - {t_s: 4.5, masses: {straight: 0.25, right: 0.25, other_side: 0.15}, uncertainty: 0.35}
            - {t_s: 6.0, masses: {straight: 0.85, right: 0.03, other_side: 0.04}, uncertainty: 0.08}
        - tp: TP3
          keyframes:
            - {t_s: 0.0, masses: {cross_horizontal: 0.15, cross_vertical: 0.35}, uncertainty: 0.50}
            - {t_s: 2.0, masses: {cross_horizontal: 0.25, cross_vertical: 0.30}, uncertainty: 0.45}
            - {t_s: 3.5, masses: {cross_horizontal: 0.85, cross_vertical: 0.05}, uncertainty: 0.10}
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
