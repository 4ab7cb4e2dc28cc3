# bftsmpc-fusion (perception_fusion service). Every key is required; docs/services.md.
service:
  domain_id: 7              # overridden by --domain, then $BFTSMPC_DOMAIN_ID
  transport: fastdds        # fastdds | cyclonedds; overridden by --transport, then $BFTSMPC_TRANSPORT
  log_level: info           # trace | debug | info | warn | error | critical | off
  heartbeat_period_s: 1.0   # bftsmpc/heartbeat period
fusion:
  max_pending_steps: 16     # incomplete steps kept while waiting for their evidence
