# scenario.yaml with DDS Security (docker-compose.secure.yml; docs/security.md): the same keys as
# ../scenario.yaml plus service.security, the files scripts/make_security.sh makes, mounted
# read-only at /opt/bftsmpc/security. Test Security.ComposeSecureConfigsAreThePlainOnesPlusSecurity
# keeps the two in step.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
  security:
    identity_ca: /opt/bftsmpc/security/ca_cert.pem
    identity_certificate: /opt/bftsmpc/security/scenario_cert.pem
    private_key: /opt/bftsmpc/security/scenario_key.pem
    permissions_ca: /opt/bftsmpc/security/ca_cert.pem
    governance: /opt/bftsmpc/security/governance.smime
    permissions: /opt/bftsmpc/security/permissions.smime
scenario:
  scenario: highway         # built-in name (scenarios/NAME.yaml) or a path; --scenario overrides
  method: inverse_plausibility
  seed: -1                  # -1: the scenario file's seed; --seed overrides
  mode: lockstep            # lockstep | realtime (5 Hz for T = 0.2 s); --realtime overrides
  step_timeout_s: 10.0      # lockstep: a step without a command for this long fails the run
  startup_timeout_s: 30.0   # wait for the three stage services to report ready
  record: true              # OUT/record.jsonl
  plots: true               # OUT/*.png through plots/plot_run.py
