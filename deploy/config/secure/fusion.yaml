# fusion.yaml with DDS Security (docker-compose.secure.yml; docs/security.md): the same keys as
# ../fusion.yaml plus service.security, the files scripts/make_security.sh makes, mounted
# read-only at /opt/bftsmpc/security. Test Security.ComposeSecureConfigsAreThePlainOnesPlusSecurity
# keeps the two in step.
service:
  domain_id: 7              # overridden by --domain, then $BFTSMPC_DOMAIN_ID
  transport: fastdds        # fastdds | cyclonedds; overridden by --transport, then $BFTSMPC_TRANSPORT
  log_level: info           # trace | debug | info | warn | error | critical | off
  heartbeat_period_s: 1.0   # bftsmpc/heartbeat period
  security:
    identity_ca: /opt/bftsmpc/security/ca_cert.pem
    identity_certificate: /opt/bftsmpc/security/fusion_cert.pem
    private_key: /opt/bftsmpc/security/fusion_key.pem
    permissions_ca: /opt/bftsmpc/security/ca_cert.pem
    governance: /opt/bftsmpc/security/governance.smime
    permissions: /opt/bftsmpc/security/permissions.smime
fusion:
  max_pending_steps: 16     # incomplete steps kept while waiting for their evidence
