# The distributed IAC stack, one service per container (docs/deploy.md).
#
#   docker-compose -f deploy/docker-compose.yml build
#   IAC_RUN_ID=run-1 docker-compose -f deploy/docker-compose.yml up
#   docker-compose -f deploy/docker-compose.yml down
#
# The same services, flags and start order as deploy/services.conf, which
# deploy/iac-stack starts as local processes: tests/deploy checks that the two
# agree. A placeholder @X@ there is ${IAC_X:-default} here, but for
# @DDS_CONFIG@, which is always the image's copy of the loopback XML, the file
# that CYCLONEDDS_URI names. Host networking with that XML keeps DDS on
# 127.0.0.1 of the host: never on eth0.
#
# Ports: with host networking nothing is mapped (compose discards `ports:`
# there, and tests/deploy refuses them): a service that listens binds the
# host's own port, as deploy/iac-stack's processes do. The Foxglove bridge's
# WebSocket is 8765 and the dashboard's HTTP 8080 (the image EXPOSEs both);
# from another machine, reach them through SSH (ssh -L 8765:127.0.0.1:8765
# -L 8080:127.0.0.1:8080 HOST). Their --port flags take ${IAC_BRIDGE_PORT:-8765}
# and ${IAC_DASHBOARD_PORT:-8080}, the manifest's @BRIDGE_PORT@ and
# @DASHBOARD_PORT@ (docs/deploy.md, "Ports").
#
# Health: the image's HEALTHCHECK (deploy/iac-healthcheck) asks iac-tool
# status whether the container's service reports ready, running, waiting or
# done; `docker-compose ps` shows it.
#
# Variables: IAC_CONFIG_DIR (a host folder, mounted read-only at /config;
# default this one, deploy/), IAC_CONFIG (the experiment JSON as the
# containers see it; default /config/experiment.json, i.e.
# deploy/experiment.json), IAC_DOMAIN (DDS domain id, default 0), IAC_RUN_ID
# (the run id, also the recording's name in the volume; default compose),
# IAC_DASHBOARD_PORT (the dashboard's port, default 8080).
# IAC_BRIDGE_PORT (the Foxglove bridge's port on the host, default 8765).
version: "3.8"

x-iac-service: &iac-service
  image: iac:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  network_mode: host
  init: true
  stop_signal: SIGTERM
  stop_grace_period: 10s
  environment:
    CYCLONEDDS_URI: file:///opt/iac/deploy/cyclonedds-loopback.xml
  volumes:
    - ${IAC_CONFIG_DIR:-.}:/config:ro

services:
  recorder:
    <<: *iac-service
    command:
      - iac-recorder
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder
      - --out
      - ${IAC_OUT:-/recordings}/${IAC_RUN_ID:-compose}.mcap
    volumes:
      - ${IAC_CONFIG_DIR:-.}:/config:ro
      - recordings:/recordings

  # An observer, no role of the run (docs/dashboard.md): http://127.0.0.1:8080/
  # on the host (host networking).
  dashboard:
    <<: *iac-service
    depends_on: [recorder]
    command:
      - iac-dashboard
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --port
      - ${IAC_DASHBOARD_PORT:-8080}

  predictor:
    <<: *iac-service
    depends_on: [dashboard]
    command:
      - iac-predictor
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder

  assessor:
    <<: *iac-service
    depends_on: [predictor]
    command:
      - iac-assessor
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder

  selector:
    <<: *iac-service
    depends_on: [assessor]
    command:
      - iac-selector
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder

  world_bridge:
    <<: *iac-service
    depends_on: [selector]
    command:
      - iac-world-bridge
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder

  foxglove_bridge:
    <<: *iac-service
    depends_on: [world_bridge]
    command:
      - iac-foxglove-bridge
      - --config
      - ${IAC_CONFIG:-/config/experiment.json}
      - --domain
      - ${IAC_DOMAIN:-0}
      - --run-id
      - ${IAC_RUN_ID:-compose}
      - --dds-config
      - /opt/iac/deploy/cyclonedds-loopback.xml
      - --stack
      - world_bridge,predictor,assessor,selector,recorder
      - --port
      - ${IAC_BRIDGE_PORT:-8765}

volumes:
  recordings:
