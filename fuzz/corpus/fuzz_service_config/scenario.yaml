# bftsmpc-scenario (scenario player). Every key is required; docs/services.md.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
scenario:
  scenario: highway         # built-in name (scenarios/NAME.yaml) or a path; --scenario overrides
  method: inverse_plausibility
  seed: -1                  # -1: the scenario file's seed; --seed overrides
  mode: lockstep            # lockstep | realtime (5 Hz for T = 0.2 s); --realtime overrides
  step_timeout_s: 10.0      # lockstep: a step without a command for this long fails the run
  startup_timeout_s: 30.0   # wait for the three stage services to report ready
  record: true              # OUT/record.jsonl
  plots: true               # OUT/*.png through plots/plot_run.py
