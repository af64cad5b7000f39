# faep serve in a container: Debian 12, multi-stage (build with the -dev packages, run with the
# shared libraries only), as an unprivileged user, state in a volume.
#   docker build -f deploy/Dockerfile -t faep .
#   docker run --rm -p 7447:7447 -v faep-state:/var/lib/faep -e FAEP_TOKEN=... faep
FROM debian:12 AS build
RUN apt-get update \
 && apt-get install -y --no-install-recommends cmake g++ make pkg-config libeigen3-dev liboctomap-dev \
      libnlopt-cxx-dev nlohmann-json3-dev libboost-dev libcli11-dev libassimp-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DFAEP_BUILD_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" --target faep \
 && install -m 0755 /build/bin/faep /usr/local/bin/faep

FROM debian:12-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends liboctomap1.9 libnlopt-cxx0 libassimp5 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 7447 --home-dir /var/lib/faep --shell /usr/sbin/nologin faep \
 && install -d -o faep -g faep -m 0700 /var/lib/faep
COPY --from=build /usr/local/bin/faep /usr/local/bin/faep
COPY deploy/faep.toml /etc/faep/faep.toml
USER faep
VOLUME /var/lib/faep
EXPOSE 7447
# 0.0.0.0 inside the container: a token is required (FAEP_TOKEN or a mounted --token-file);
# without one faep serve refuses to start.
ENTRYPOINT ["/usr/local/bin/faep", "serve", "--config", "/etc/faep/faep.toml", "--listen", "0.0.0.0:7447", "--state-dir", "/var/lib/faep"]
