# The image of the distributed IAC stack (deploy/docker-compose.yml): Debian 12
# with the project's Debian packages, the services built with CMake and put on
# PATH, and the repository (so its loopback Cyclone XML) at /opt/iac.
#
#   docker-compose -f deploy/docker-compose.yml build     (context: the repository)
#   docker build -f deploy/Dockerfile -t iac:latest .
FROM debian:bookworm

ARG JOBS=2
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
# along with the sources (where no .dockerignore keeps it out) is never reused.
RUN rm -rf build build-* out \
 && cmake -S . -B /var/tmp/iac-build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DIAC_BENCHMARKS=OFF -DIAC_WERROR=OFF \
 && cmake --build /var/tmp/iac-build -j "$JOBS" \
      --target iac-world-bridge iac-predictor iac-assessor iac-selector iac-recorder iac-run iac-foxglove-bridge \
 && find /var/tmp/iac-build/services -maxdepth 2 -type f -name 'iac-*' -perm -u+x \
      -exec install -m 0755 {} /usr/local/bin/ \; \
 && rm -rf /var/tmp/iac-build

# Only loopback: the stack runs with host networking and this XML
# (deploy/cyclonedds-loopback.xml), never with Cyclone's default of eth0.
ENV CYCLONEDDS_URI=file:///opt/iac/deploy/cyclonedds-loopback.xml

# The recorder writes here (the compose file mounts the named volume
# "recordings").
VOLUME /recordings
CMD ["iac-run", "--help"]
