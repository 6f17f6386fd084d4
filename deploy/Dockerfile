# The image of the distributed IAC stack (deploy/docker-compose.yml,
# docs/deploy.md "The image"), in two stages:
#
#   build    Debian 12 with the project's Debian packages (deploy/debian-packages.txt:
#            compilers, the -dev packages): builds the executables of TARGETS and
#            lists the Debian packages of the shared libraries they load
#            (deploy/runtime-packages)
#   runtime  debian:bookworm-slim with only those packages, the executables and
#            deploy/iac-healthcheck on PATH and the loopback Cyclone XML; runs as
#            the user iac (uid 10001), with a HEALTHCHECK through iac-tool status
#
#   docker-compose -f deploy/docker-compose.yml build     (context: the repository)
#   docker build -f deploy/Dockerfile -t iac:latest .
FROM debian:bookworm AS build

ARG JOBS=2
# The executables the image holds: every binary of deploy/services.conf, and
# iac-tool for the HEALTHCHECK (tests/deploy/container_check.py checks both).
ARG TARGETS="iac-world-bridge iac-predictor iac-assessor iac-selector iac-recorder iac-tool iac-run iac-dashboard iac-foxglove-bridge"
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8

# The packages first, in a layer of their own: it is rebuilt only when the
# list changes.
COPY deploy/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && grep -vE '^[[:space:]]*(#|$)' /tmp/debian-packages.txt \
    | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt

WORKDIR /opt/iac
COPY . /opt/iac

# Built outside the source tree, so that a build folder of the host's copied
# along with the sources (where no .dockerignore keeps it out) is never
# reused. The executables go to /stage/bin, with the list of the runtime
# packages they need in /stage/runtime-packages.txt.
RUN rm -rf build build-* out \
 && cmake -S . -B /var/tmp/iac-build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DIAC_BENCHMARKS=OFF -DIAC_WERROR=OFF \
 && cmake --build /var/tmp/iac-build -j "$JOBS" --target $TARGETS \
 && mkdir -p /stage/bin \
 && for t in $TARGETS; do \
      find /var/tmp/iac-build/services -maxdepth 2 -type f -name "$t" -perm -u+x \
        -exec install -m 0755 {} /stage/bin/ \; ; \
      test -x "/stage/bin/$t" || { echo "Dockerfile: target $t built no executable" >&2; exit 1; }; \
    done \
 && deploy/runtime-packages /stage/bin/* > /stage/runtime-packages.txt \
 && echo libjs-chart.js >> /stage/runtime-packages.txt \
 && install -m 0755 deploy/iac-healthcheck /stage/bin/ \
 && mkdir -p /stage/share/iac \
 && cp -r /var/tmp/iac-build/services/dashboard-web /stage/share/iac/dashboard \
 && rm -rf /var/tmp/iac-build

FROM debian:bookworm-slim AS runtime

ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8

# Only the shared libraries' packages (no -dev package, no compiler).
COPY --from=build /stage/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && xargs apt-get install -y --no-install-recommends < /tmp/runtime-packages.txt \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt

# The user the services run as, and the recordings folder it writes (a new
# named volume takes the folder's owner from the image).
RUN groupadd --system --gid 10001 iac \
 && useradd --system --uid 10001 --gid iac --home-dir /home/iac --create-home \
      --shell /usr/sbin/nologin iac \
 && mkdir -p /recordings \
 && chown iac:iac /recordings

COPY --from=build /stage/bin/ /usr/local/bin/
# The dashboard's page, where iac-dashboard looks for it (../share/iac/dashboard);
# Chart.js comes from Debian's libjs-chart.js, added to the runtime packages
# in the build stage (runtime-packages finds shared libraries only).
COPY --from=build /stage/share/ /usr/local/share/
# Only loopback: the stack runs with host networking and this XML
# (deploy/cyclonedds-loopback.xml), never with Cyclone's default of eth0. The
# path is the one the build compiled in as the services' default.
COPY deploy/cyclonedds-loopback.xml /opt/iac/deploy/cyclonedds-loopback.xml
COPY deploy/experiment.json /opt/iac/deploy/experiment.json
ENV CYCLONEDDS_URI=file:///opt/iac/deploy/cyclonedds-loopback.xml

# The Foxglove bridge (ws://127.0.0.1:8765) and the dashboard
# (http://127.0.0.1:8080/). With the compose file's host networking they
# listen on the host's own ports: EXPOSE documents them, nothing is mapped
# (docs/deploy.md, "Ports").
EXPOSE 8765 8080

# The recorder writes here (the compose file mounts the named volume
# "recordings").
VOLUME /recordings
WORKDIR /home/iac
USER iac

# Healthy when the container's service reports ready, running, waiting or
# done on the status topic (deploy/iac-healthcheck reads the service's name,
# domain and run id from its command line, then asks iac-tool status).
HEALTHCHECK --interval=15s --timeout=10s --start-period=30s --retries=3 \
  CMD ["iac-healthcheck", "--timeout", "5"]
CMD ["iac-run", "--help"]
