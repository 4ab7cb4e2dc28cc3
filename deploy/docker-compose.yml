# bftsmpc as four containers on one host: host network, the host's IPC namespace, one uid, so
# that Fast DDS uses shared memory between them (all three are needed; "discovery works, no
# data" otherwise). The bridge-network variant is docker-compose.bridge.yml. docs/deploy.md.
#
#   deploy/base_image.sh                                   # once: FROM debian:12 without a registry
#   docker-compose -f deploy/docker-compose.yml build      # compiles the services in the image
#   BFTSMPC_OUT=$PWD/out/compose docker-compose -f deploy/docker-compose.yml up -d
#   ... OUT/summary.json appears when the player is done ...
#   docker-compose -f deploy/docker-compose.yml down -t 2
#
# Environment (all optional): BFTSMPC_IMAGE (default bftsmpc:latest), BFTSMPC_TRANSPORT
# (fastdds | cyclonedds), BFTSMPC_DOMAIN_ID (7), BFTSMPC_RUN_ID (1; the stages serve this run
# only, as `bftsmpc run` starts them), BFTSMPC_SCENARIO (highway), BFTSMPC_METHOD
# (inverse_plausibility), BFTSMPC_OUT (the player's output directory on the host, writable by
# uid 1000; default ./out next to this file).
version: "3.8"

x-service: &service
  image: ${BFTSMPC_IMAGE:-bftsmpc:latest}
  network_mode: host
  ipc: host
  user: "1000:1000"
  # catatonit as PID 1 forwards SIGTERM: a container stops in well under a second.
  init: true
  stop_grace_period: 2s
  environment:
    BFTSMPC_TRANSPORT: ${BFTSMPC_TRANSPORT:-fastdds}
    BFTSMPC_DOMAIN_ID: ${BFTSMPC_DOMAIN_ID:-7}
  volumes:
    - ./config:/opt/bftsmpc/config:ro

x-stage: &stage
  <<: *service
  # A stage that fails is restarted; it serves the next run of the same run id's set.
  restart: on-failure

services:
  fusion:
    <<: *stage
    # The one service that builds the image (the others use it): `docker-compose build` compiles
    # once, not four times.
    build:
      context: ..
      dockerfile: deploy/Dockerfile
      target: runtime
    command: ["bftsmpc-fusion", "--config", "config/fusion.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
  belief:
    <<: *stage
    command: ["bftsmpc-belief", "--config", "config/belief.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
  planner:
    <<: *stage
    command: ["bftsmpc-planner", "--config", "config/planner.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
  player:
    <<: *service
    # Runs the scenario once (lockstep: it waits until the stages report ready), writes
    # OUT/summary.json and record.jsonl, and exits.
    restart: "no"
    depends_on: [fusion, belief, planner]
    command: ["bftsmpc-scenario", "--config", "config/scenario.yaml", "--out", "out",
              "--scenario", "${BFTSMPC_SCENARIO:-highway}", "--method", "${BFTSMPC_METHOD:-inverse_plausibility}",
              "--run-id", "${BFTSMPC_RUN_ID:-1}", "--no-plots"]
    volumes:
      - ./config:/opt/bftsmpc/config:ro
      - ${BFTSMPC_OUT:-./out}:/opt/bftsmpc/out
