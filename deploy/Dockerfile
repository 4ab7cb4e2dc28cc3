# One image for every bftsmpc service; the compose file picks the executable per container.
# Built from Debian 12 packages only (scripts/install_deps.sh), nothing downloaded at run time.
FROM debian:12
WORKDIR /opt/bftsmpc
COPY . /opt/bftsmpc
RUN ./scripts/install_deps.sh && ./scripts/build.sh && rm -rf build/CMakeFiles
ENV PATH=/opt/bftsmpc/build/bin:$PATH
# A non-root user shared by all containers: Fast DDS shared memory needs the same uid everywhere.
RUN useradd --uid 1000 --create-home bftsmpc
USER bftsmpc
