# Two EVs on a 3-lane highway (docs/scenarios.md "Several ego vehicles"). Both are faster than the
# traffic; EV ev1 comes up from behind in the middle lane faster than ev0 and overtakes it, while ev0
# closes on the slower TP1 in the right lane. Each EV is planned by its own pipeline and is a TP
# (candidates plan and deviates) for the other.
name: two_ev_highway
description: >-
  3-lane highway with two EVs. ev0 starts on the right lane at 25 m/s behind the slower TP1
  (20 m/s); ev1 starts 30 m behind it on the middle lane at 31 m/s and overtakes it. TP2 drives on
  the left lane at 22 m/s. Both TPs keep their lanes; the intention estimate says so with some
  uncertainty.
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
    - {style: solid, points: [[-60, 0.0], [700, 0.0]]}
    - {style: dashed, points: [[-60, 3.5], [700, 3.5]]}
    - {style: dashed, points: [[-60, 7.0], [700, 7.0]]}
    - {style: solid, points: [[-60, 10.5], [700, 10.5]]}
ego:
  length_m: 5.0
  width_m: 2.0
  initial_state: {x_m: 0.0, vx_mps: 25.0, y_m: 1.75, vy_mps: 0.0}
  v_ref_mps: 28.0
  reference_lane: right
  limits:
    y_m: [1.0, 9.5]
    vx_mps: [0.0, 40.0]
    vy_mps: [-3.0, 3.0]
    ax_mps2: [-9.0, 5.0]
    ay_mps2: [-4.0, 4.0]
other_egos:
  plan_uncertainty: 0.1
  vehicles:
    - id: ev1
      length_m: 5.0
      width_m: 2.0
      initial_state: {x_m: -30.0, vx_mps: 31.0, y_m: 5.25, vy_mps: 0.0}
      v_ref_mps: 32.0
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
  - id: TP1
    type: vehicle
    length_m: 5.0
    width_m: 2.0
    initial_state: {x_m: 45.0, y_m: 1.75, speed_mps: 20.0}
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
    initial_state: {x_m: 20.0, y_m: 8.75, speed_mps: 22.0}
    candidates:
      - {name: keep, anchor: path, speed_mps: 22.0, path: [[-100, 8.75], [1000, 8.75]]}
      - {name: change, anchor: measured, speed_mps: 22.0, path: [[-100, 5.25], [1000, 5.25]]}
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
        - tp: TP1
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.55, change: 0.10}, uncertainty: 0.35}
            - {t_s: 3.0, masses: {keep: 0.86, change: 0.04}, uncertainty: 0.10}
        - tp: TP2
          keyframes:
            - {t_s: 0.0, masses: {keep: 0.50, change: 0.10}, uncertainty: 0.40}
            - {t_s: 3.0, masses: {keep: 0.85, change: 0.05}, uncertainty: 0.10}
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
