# bftsmpc services as one image; the compose files pick the executable per container.
# Debian 12 packages only (no registry: FROM debian:12 is the image deploy/base_image.sh makes).
#
# Stages (the legacy builder builds the stages up to --target in order, so `--target prebuilt`
# never runs the compile stage below it):
#   runtime-base  the runtime libraries (deploy/runtime-packages.txt), user bftsmpc (uid 1000)
#   prebuilt      runtime-base + the host's build/bin (the compose test: no compile in the image)
#   build         the -dev packages (scripts/install_deps.sh --build-only), compiles the services
#   runtime       runtime-base + the build stage's executables (the default, last stage)
# Context: the repository root (.dockerignore keeps build/ out except build/bin/).

FROM debian:12 AS runtime-base
COPY deploy/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive xargs -a /tmp/runtime-packages.txt \
      apt-get install -y -qq --no-install-recommends >/dev/null \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /tmp/runtime-packages.txt
# One uid for every container: Fast DDS shared memory (ipc: host) is only opened by the same user.
RUN useradd --uid 1000 --user-group --create-home bftsmpc \
 && mkdir -p /opt/bftsmpc/out && chown bftsmpc:bftsmpc /opt/bftsmpc/out
COPY scenarios /opt/bftsmpc/scenarios
ENV PATH=/opt/bftsmpc/bin:$PATH \
    BFTSMPC_SCENARIOS_DIR=/opt/bftsmpc/scenarios
WORKDIR /opt/bftsmpc

FROM runtime-base AS prebuilt
COPY build/bin/bftsmpc-scenario build/bin/bftsmpc-fusion build/bin/bftsmpc-belief \
     build/bin/bftsmpc-planner build/bin/libpardiso.so /opt/bftsmpc/bin/
USER bftsmpc

FROM debian:12 AS build
COPY scripts/install_deps.sh /tmp/install_deps.sh
RUN /tmp/install_deps.sh --build-only && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release >/dev/null \
 && cmake --build /build -j"$(nproc)" \
      --target bftsmpc-scenario bftsmpc-fusion bftsmpc-belief bftsmpc-planner

FROM runtime-base AS runtime
# libpardiso.so is a DT_NEEDED library of the planner, found through $ORIGIN: same directory.
COPY --from=build /build/bin/bftsmpc-scenario /build/bin/bftsmpc-fusion /build/bin/bftsmpc-belief \
     /build/bin/bftsmpc-planner /build/bin/libpardiso.so /opt/bftsmpc/bin/
USER bftsmpc
