# DDS Security on top of docker-compose.yml (or docker-compose.bridge.yml): every service gets
# its own identity and the signed governance and permissions (docs/security.md), so only these
# four containers (and a monitor with the read-only identity) are on the bus, everything is
# encrypted, and each writes only its own topics.
#
#   scripts/make_security.sh deploy/security/run        # once; as uid 1000, or chown -R 1000 it
#   BFTSMPC_OUT=$PWD/out/compose docker-compose -f deploy/docker-compose.yml \
#       -f deploy/docker-compose.secure.yml up -d
#
# Environment: as docker-compose.yml, plus BFTSMPC_SECURITY_DIR (the directory the script made,
# default ./security/run next to this file), mounted read-only at /opt/bftsmpc/security. The
# configs are config/secure/*.yaml: the plain ones plus service.security.
version: "3.8"

services:
  fusion:
    command: ["bftsmpc-fusion", "--config", "config/secure/fusion.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
    volumes:
      - ${BFTSMPC_SECURITY_DIR:-./security/run}:/opt/bftsmpc/security:ro
  belief:
    command: ["bftsmpc-belief", "--config", "config/secure/belief.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
    volumes:
      - ${BFTSMPC_SECURITY_DIR:-./security/run}:/opt/bftsmpc/security:ro
  planner:
    command: ["bftsmpc-planner", "--config", "config/secure/planner.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
    volumes:
      - ${BFTSMPC_SECURITY_DIR:-./security/run}:/opt/bftsmpc/security:ro
  player:
    command: ["bftsmpc-scenario", "--config", "config/secure/scenario.yaml", "--out", "out",
              "--scenario", "${BFTSMPC_SCENARIO:-highway}", "--method", "${BFTSMPC_METHOD:-inverse_plausibility}",
              "--run-id", "${BFTSMPC_RUN_ID:-1}", "--no-plots"]
    volumes:
      - ${BFTSMPC_SECURITY_DIR:-./security/run}:/opt/bftsmpc/security:ro
