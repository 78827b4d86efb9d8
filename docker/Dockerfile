# uav-crowd as one image: the stack every test runs on (requirements.txt's pinned wheels, the
# CMake-export fix-up and the colcon build of tools/bootstrap.sh), on Debian 12's Python 3.11.
#   make image                      # podman (runc) or Docker, whichever has an engine here
#   docker build -f docker/Dockerfile -t uav-crowd:latest .
# BASE names the base image: debian:bookworm from a registry, or where none can be reached the
# same image made with debootstrap (tools/image.py does that and passes
# BASE=localhost/debian:bookworm). Apt versions are bookworm's main archive's (pinned).
ARG BASE=debian:bookworm

# deps: the interpreter and the venv with every pinned wheel; the image that runs is built on
# it, so the 1.5 GB venv is one shared layer, never copied (or hashed) again on a rebuild.
FROM ${BASE} AS deps
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3.11=3.11.2-6+deb12u8 python3.11-venv=3.11.2-6+deb12u8 \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/*
WORKDIR /opt/uav-crowd
# pip's settings for this stage's RUN only (ARGs are not kept in the image's environment).
# The default fetches the CPU build of torch; tools/image.py passes the host's own (local
# wheels, certificate), whose files it mounts read-only for the build: none is in a layer.
ARG PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cpu
ARG PIP_FIND_LINKS=
ARG PIP_CERT=
# Dependencies first: this layer changes only with requirements.txt or the bootstrap.
COPY requirements.txt ./
COPY tools/bootstrap.sh tools/fix_cmake_exports.py tools/
RUN tools/bootstrap.sh --venv-only && rm -rf /root/.cache

# build: the compilers colcon needs for the messages, and the colcon build; not shipped.
FROM deps AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3.11-dev=3.11.2-6+deb12u8 gcc=4:12.2.0-3 g++=4:12.2.0-3 cmake=3.25.1-1 make=4.3-4.1 \
    && rm -rf /var/lib/apt/lists/*
# The messages next: their rosidl build is most of colcon's time (about 2 of 2.5 minutes).
COPY src/uav_crowd_msgs src/uav_crowd_msgs
RUN tools/bootstrap.sh
# Then every source; a change here rebuilds from this line only (the messages incrementally).
# SOURCE_REVISION: tools/image.py --source-change sets it to time a source-only rebuild.
ARG SOURCE_REVISION=
COPY src src
RUN echo "source revision ${SOURCE_REVISION}" && tools/bootstrap.sh \
    && find build -name '*.o' -delete && rm -rf log

# The image that runs: deps (no compilers, headers or apt lists) and the built workspace.
FROM deps
RUN useradd --create-home --uid 1000 --user-group uav && mkdir -p /data && chown uav:uav /data
# --symlink-install: install/ points into build/ and src/, so all three come along.
COPY --from=build /opt/uav-crowd/src src
COPY --from=build /opt/uav-crowd/build build
COPY --from=build /opt/uav-crowd/install install
COPY tools/env.sh tools/
COPY docker/entrypoint.sh docker/
USER uav
ENV HOME=/home/uav ROS_LOG_DIR=/home/uav/.ros/log
# The recording and the ledger (world, orchestrator); the keystore arrives as a secret at
# /run/secrets/keystore. uav_crowd_bringup.service checks both before anything starts.
VOLUME ["/data"]
ENTRYPOINT ["/opt/uav-crowd/docker/entrypoint.sh"]
CMD ["--help"]
