# belief.yaml with DDS Security (docker-compose.secure.yml; docs/security.md): the same keys as
# ../belief.yaml plus service.security, the files scripts/make_security.sh makes, mounted
# read-only at /opt/bftsmpc/security. Test Security.ComposeSecureConfigsAreThePlainOnesPlusSecurity
# keeps the two in step.
service:
  domain_id: 7
  transport: fastdds
  log_level: info
  heartbeat_period_s: 1.0
  security:
    identity_ca: /opt/bftsmpc/security/ca_cert.pem
    identity_certificate: /opt/bftsmpc/security/belief_cert.pem
    private_key: /opt/bftsmpc/security/belief_key.pem
    permissions_ca: /opt/bftsmpc/security/ca_cert.pem
    governance: /opt/bftsmpc/security/governance.smime
    permissions: /opt/bftsmpc/security/permissions.smime
belief:
  method: from_run          # from_run (the run_control's method) | most_likely | all | probability | inverse_plausibility | tightening
