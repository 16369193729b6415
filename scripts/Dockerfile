# rrcf in a container: Debian 12's packages, built and installed as make install does.
#   docker build -t rrcf:0.1.0 -f scripts/Dockerfile .   (from the source tree; or podman; docs/cluster.md's Kubernetes Job names this image)
#   docker run --rm -v "$PWD/results:/results" rrcf:0.1.0 rrcf explain --spec /usr/local/share/rrcf/configs/taxi-v3.yaml ...
# The packages come from scripts/install-deps.sh, the one list of them (no second copy here).
FROM debian:12
COPY scripts/install-deps.sh /tmp/rrcf/scripts/install-deps.sh
RUN apt-get update && /tmp/rrcf/scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /tmp/rrcf
RUN make -C /tmp/rrcf install PREFIX=/usr/local BUILD=/tmp/rrcf-build && rm -rf /tmp/rrcf /tmp/rrcf-build
WORKDIR /work
CMD ["rrcf", "--help"]
