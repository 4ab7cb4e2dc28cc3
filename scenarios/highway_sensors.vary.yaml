# The highway_sensors family for campaigns: the highway's start gaps, speeds and TP2's switch time
# (as highway.vary.yaml); the evidence comes from the simulated sensors, whose noise the seed draws
# already, so no evidence number is varied. Chosen before any varied run was looked at.
scenario: highway_sensors
vary:
  - {key: ego.initial_state.vx_mps, offset: [-1.0, 1.0]}
  - {key: "traffic_participants[TP1].initial_state.x_m", offset: [-5.0, 5.0]}
  - {key: "traffic_participants[TP1].initial_state.speed_mps", offset: [-2.0, 2.0]}
  - {key: "traffic_participants[TP2].initial_state.x_m", offset: [-5.0, 5.0]}
  - {key: "traffic_participants[TP2].initial_state.speed_mps", offset: [-1.5, 1.5]}
  - {key: "traffic_participants[TP2].behaviour[1].from_s", offset: [-1.0, 1.0]}
