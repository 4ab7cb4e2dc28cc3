# bftsmpc as four containers on one host. Validate without an engine:
#   docker-compose -f deploy/docker-compose.yml config -q
# Fast DDS shared memory between containers needs host networking, ipc: host and one uid
# (the classic "discovery works, no data" otherwise); multicast discovery needs host networking too.
version: "3.8"

x-service: &service
  image: bftsmpc:${BFTSMPC_VERSION:-latest}
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  network_mode: host
  ipc: host
  user: "1000:1000"
  restart: on-failure
  environment:
    BFTSMPC_TRANSPORT: ${BFTSMPC_TRANSPORT:-fastdds}
    BFTSMPC_DOMAIN_ID: ${BFTSMPC_DOMAIN_ID:-7}
  volumes:
    - ./config:/opt/bftsmpc/deploy/config:ro
    - ${BFTSMPC_OUT:-./out}:/opt/bftsmpc/out

services:
  planner:
    <<: *service
    command: ["bftsmpc-planner", "--config", "deploy/config/planner.yaml"]
  belief:
    <<: *service
    command: ["bftsmpc-belief", "--config", "deploy/config/belief.yaml"]
  perception_fusion:
    <<: *service
    command: ["bftsmpc-fusion", "--config", "deploy/config/fusion.yaml"]
  scenario:
    <<: *service
    depends_on: [planner, belief, perception_fusion]
    command: ["bftsmpc-scenario", "--config", "deploy/config/scenario.yaml", "--out", "out"]
