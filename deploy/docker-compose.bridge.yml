# bftsmpc as four containers on a bridge network (each container its own network namespace, as
# on separate hosts): UDP only, no shared memory, discovery by unicast peer lists to fixed
# addresses (deploy/transport/: Fast DDS's initial peers, Cyclone DDS's Peers). Works the same
# with BFTSMPC_TRANSPORT=fastdds or cyclonedds. The host-network variant is docker-compose.yml;
# the same image, environment and commands (docs/deploy.md).
#
#   BFTSMPC_OUT=$PWD/out/bridge docker-compose -f deploy/docker-compose.bridge.yml up -d
#   docker-compose -f deploy/docker-compose.bridge.yml down -t 2
version: "3.8"

x-service: &service
  image: ${BFTSMPC_IMAGE:-bftsmpc:latest}
  user: "1000:1000"
  init: true
  stop_grace_period: 2s
  environment:
    BFTSMPC_TRANSPORT: ${BFTSMPC_TRANSPORT:-fastdds}
    BFTSMPC_DOMAIN_ID: ${BFTSMPC_DOMAIN_ID:-7}
    FASTRTPS_DEFAULT_PROFILES_FILE: /opt/bftsmpc/transport/fastdds_bridge.xml
    CYCLONEDDS_URI: file:///opt/bftsmpc/transport/cyclonedds_bridge.xml
  volumes:
    - ./config:/opt/bftsmpc/config:ro
    - ./transport:/opt/bftsmpc/transport:ro

x-stage: &stage
  <<: *service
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
    networks:
      bftsmpc: {ipv4_address: 10.89.7.12}
  belief:
    <<: *stage
    command: ["bftsmpc-belief", "--config", "config/belief.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
    networks:
      bftsmpc: {ipv4_address: 10.89.7.13}
  planner:
    <<: *stage
    command: ["bftsmpc-planner", "--config", "config/planner.yaml", "--run-id", "${BFTSMPC_RUN_ID:-1}"]
    networks:
      bftsmpc: {ipv4_address: 10.89.7.14}
  player:
    <<: *service
    restart: "no"
    depends_on: [fusion, belief, planner]
    command: ["bftsmpc-scenario", "--config", "config/scenario.yaml", "--out", "out",
              "--scenario", "${BFTSMPC_SCENARIO:-highway}", "--method", "${BFTSMPC_METHOD:-inverse_plausibility}",
              "--run-id", "${BFTSMPC_RUN_ID:-1}", "--no-plots"]
    volumes:
      - ./config:/opt/bftsmpc/config:ro
      - ./transport:/opt/bftsmpc/transport:ro
      - ${BFTSMPC_OUT:-./out}:/opt/bftsmpc/out
    networks:
      bftsmpc: {ipv4_address: 10.89.7.11}

networks:
  bftsmpc:
    driver: bridge
    ipam:
      config:
        - subnet: 10.89.7.0/24
