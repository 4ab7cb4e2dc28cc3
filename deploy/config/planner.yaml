# bftsmpc-planner (SMPC service). Every key is required; docs/services.md.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
planner:
  size_law: from_run        # from_run (the run spec's size law) | confidence_region | linearized_gaussian
  deadline_s: 0.2           # solves longer than this are counted as deadline_misses (one control period)
  max_pending_steps: 16
