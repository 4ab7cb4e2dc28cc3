# The highway family for campaigns (bftsmpc campaign highway --vary scenarios/highway.vary.yaml):
# per seed, every number below gets a uniform draw from its range (docs/campaign.md, "Vary files").
# Ranges: about ±12 % of each start gap and speed, so that the situation stays the paper's (TP1
# slower ahead in the EV's lane, TP2 beside it about to cut in) while the timing of the encounter
# moves by a second or more; switch and keyframe times move by up to ±1 s, keeping their order
# (every range lies between its neighbours'); every keyframe's masses and uncertainty move by up to
# ±0.05 each before renormalisation. Chosen before any varied run was looked at.
scenario: highway
vary:
  - {key: ego.initial_state.vx_mps, offset: [-1.0, 1.0]}
  - {key: "traffic_participants[TP1].initial_state.x_m", offset: [-5.0, 5.0]}
  - {key: "traffic_participants[TP1].initial_state.speed_mps", offset: [-2.0, 2.0]}
  - {key: "traffic_participants[TP2].initial_state.x_m", offset: [-5.0, 5.0]}
  - {key: "traffic_participants[TP2].initial_state.speed_mps", offset: [-1.5, 1.5]}
  - {key: "traffic_participants[TP2].behaviour[1].from_s", offset: [-1.0, 1.0]}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[0]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[1].t_s", offset: [-1.0, 1.0]}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[1]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[0]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[1].t_s", offset: [-0.5, 0.5]}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[1]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[2].t_s", offset: [-0.5, 0.5]}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[2]", masses_offset: 0.05}
