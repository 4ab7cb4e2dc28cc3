# The intersection family for campaigns (bftsmpc campaign intersection --vary
# scenarios/intersection.vary.yaml): per seed, every number below gets a uniform draw from its
# range (docs/campaign.md, "Vary files"). The cyclists start up to ±2 m (±0.5 s at 4 m/s) earlier
# or later on their paths and ride ±0.5 m/s faster or slower, the pedestrian starts at 0.3-0.7 m/s,
# the EV at 8.5-9.5 m/s, so who reaches the junction first changes between seeds; keyframe times
# move by up to ±0.4 s (each range lies between its neighbours', so the order stays) and every
# first keyframe's masses and uncertainty by up to ±0.05 each before renormalisation. Chosen before
# any varied run was looked at.
scenario: intersection
vary:
  - {key: ego.initial_state.vx_mps, offset: [-0.5, 0.5]}
  - {key: "traffic_participants[TP1].initial_state.y_m", offset: [-2.0, 2.0]}
  - {key: "traffic_participants[TP1].initial_state.speed_mps", offset: [-0.5, 0.5]}
  - {key: "traffic_participants[TP2].initial_state.y_m", offset: [-2.0, 2.0]}
  - {key: "traffic_participants[TP2].initial_state.speed_mps", offset: [-0.5, 0.5]}
  - {key: "traffic_participants[TP3].initial_state.speed_mps", offset: [-0.2, 0.2]}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[0]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[1].t_s", offset: [-0.4, 0.4]}
  - {key: "evidence.sources[intention_estimate].profiles[TP1].keyframes[2].t_s", offset: [-0.4, 0.4]}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[0]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[1].t_s", offset: [-0.4, 0.4]}
  - {key: "evidence.sources[intention_estimate].profiles[TP2].keyframes[2].t_s", offset: [-0.4, 0.4]}
  - {key: "evidence.sources[intention_estimate].profiles[TP3].keyframes[0]", masses_offset: 0.05}
  - {key: "evidence.sources[intention_estimate].profiles[TP3].keyframes[1].t_s", offset: [-0.4, 0.4]}
  - {key: "evidence.sources[intention_estimate].profiles[TP3].keyframes[2].t_s", offset: [-0.4, 0.4]}
