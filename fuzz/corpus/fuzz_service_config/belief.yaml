# bftsmpc-belief (opinion -> risk service). Every key is required; docs/services.md.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
belief:
  method: from_run          # from_run (the run_control's method) | most_likely | all | probability | inverse_plausibility | tightening
