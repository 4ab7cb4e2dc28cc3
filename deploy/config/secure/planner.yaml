# planner.yaml with DDS Security (docker-compose.secure.yml; docs/security.md): the same keys as
# ../planner.yaml plus service.security, the files scripts/make_security.sh makes, mounted
# read-only at /opt/bftsmpc/security. Test Security.ComposeSecureConfigsAreThePlainOnesPlusSecurity
# keeps the two in step.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
  security:
    identity_ca: /opt/bftsmpc/security/ca_cert.pem
    identity_certificate: /opt/bftsmpc/security/planner_cert.pem
    private_key: /opt/bftsmpc/security/planner_key.pem
    permissions_ca: /opt/bftsmpc/security/ca_cert.pem
    governance: /opt/bftsmpc/security/governance.smime
    permissions: /opt/bftsmpc/security/permissions.smime
planner:
  size_law: from_run        # from_run (the run spec's size law) | confidence_region | linearized_gaussian
  deadline_s: 0.2           # solves longer than this are counted as deadline_misses (one control period)
  max_pending_steps: 16
  # Solver settings under the run's problem: any key of a planner settings file
  # (planner_settings.example.yaml) except the problem's (T, N, weights, bounds, lanes, EV size,
  # size law, footprint factor, beta cap, degraded choice, linear solver: those come with the
  # run spec). {} = the library's defaults. In lockstep runs max_cpu_time_s and
  # step_time_budget_s are raised to 10 s / 60 s for determinism; in real time they apply.
  solver: {}
