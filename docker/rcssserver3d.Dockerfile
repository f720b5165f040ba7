# tfswalk-rcssserver3d: the real upstream rcssserver3d 0.7.3 (SimSpark 0.3.2), built from its
# public release source, set up for training (sync mode, no real time, trial rules; see
# docker/rcssserver3d-entrypoint.sh). Needs internet access while it builds (Debian packages
# and the source repository). From the repository root:
#   docker build -f docker/rcssserver3d.Dockerfile -t tfswalk-rcssserver3d:0.7.3 .
#   docker run --rm -p 3100:3100 -p 3200:3200 tfswalk-rcssserver3d:0.7.3
# Stage 1 compiles spark then rcssserver3d into $PREFIX; the final stage has the run-time
# libraries only (no compilers, no -dev packages) and runs as a non-root user.

FROM debian:bookworm-slim AS build
# The release commit "rcssserver3d-0.7.3" (simspark 0.3.2); the build checks that it got it.
ARG SIMSPARK_REPO=https://github.com/BerlinUnited/SimSpark-SPL
ARG SIMSPARK_COMMIT=e1f3c0afbe4d1bf9f721cb16349bfad8348e8c70
ARG PREFIX=/opt/simspark
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
       ca-certificates git cmake g++ make pkg-config \
       libode-dev libboost-thread-dev libboost-system-dev libboost-regex-dev libboost-date-time-dev \
       ruby ruby-dev libfreetype-dev libdevil-dev libsdl1.2-dev libgl-dev libglu1-mesa-dev zlib1g-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src/simspark
# Only the release commit is fetched (a server that refuses fetches by commit id gets the
# default branch, which holds it); the last line checks that the tree is that commit.
RUN git init -q . \
    && { git fetch -q --depth 1 "$SIMSPARK_REPO" "$SIMSPARK_COMMIT" || git fetch -q "$SIMSPARK_REPO"; } \
    && git -c advice.detachedHead=false checkout -q "$SIMSPARK_COMMIT" \
    && test "$(git rev-parse HEAD)" = "$SIMSPARK_COMMIT"
# Switch the Qt 4 GUI parts off (the Carbon GUI, the Qt input and OpenGL plugins, the
# sparkgui/soccer GUI plugins of rcssserver3d): Debian has no Qt 4, and the server does not
# need them. The find_package calls are commented out, the two Qt plugins dropped from the
# plugin list, and Carbon turned off with -DBUILD_CARBON=OFF below; the greps stop the build
# when an edit did not take. Nothing else is changed: the server listens on every interface
# as upstream does, which a container needs.
RUN sed -i 's/^find_package(Qt4 /# no Qt 4 on Debian: &/' spark/CMakeLists.txt \
    && sed -i -E '/^ *add_subdirectory\((inputqt|openglsysqt)\) *$/d' spark/plugin/CMakeLists.txt \
    && sed -i -E 's/^find_package\((Carbon|Qt4)[ )]/# no Qt 4 on Debian: &/' rcssserver3d/CMakeLists.txt \
    && ! grep -nE '^find_package\((Qt4|Carbon)[ )]' spark/CMakeLists.txt rcssserver3d/CMakeLists.txt \
    && ! grep -nE 'add_subdirectory\((inputqt|openglsysqt)\)' spark/plugin/CMakeLists.txt \
    && test "$(grep -c '^# no Qt 4 on Debian' rcssserver3d/CMakeLists.txt)" = 2
ENV PATH=${PREFIX}/bin:${PATH} \
    PKG_CONFIG_PATH=${PREFIX}/lib/pkgconfig:${PREFIX}/lib/simspark/pkgconfig \
    LD_LIBRARY_PATH=${PREFIX}/lib:${PREFIX}/lib/simspark:${PREFIX}/lib/rcssserver3d
RUN for part in spark rcssserver3d; do \
      cmake -S "$part" -B "/src/build-$part" -DCMAKE_BUILD_TYPE=Release -DBUILD_CARBON=OFF \
            -DCMAKE_INSTALL_PREFIX="$PREFIX" -DCMAKE_PREFIX_PATH="$PREFIX" \
      && make -C "/src/build-$part" -j"$(nproc)" \
      && make -C "/src/build-$part" install \
      || exit 1; \
    done \
    && test -x "$PREFIX/bin/rcssserver3d" \
    && rm -rf "$PREFIX/include"

FROM debian:bookworm-slim
ARG PREFIX=/opt/simspark
# Run-time libraries of the build above (Debian 12 names; boost atomic comes in through
# boost thread's CMake target).
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
       libode8 libboost-thread1.74.0 libboost-system1.74.0 libboost-regex1.74.0 \
       libboost-date-time1.74.0 libboost-atomic1.74.0 ruby libdevil1c2 libsdl1.2debian \
       libfreetype6 libgl1 libglu1-mesa \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 rcss
COPY --from=build ${PREFIX} ${PREFIX}
COPY docker/rcssserver3d-entrypoint.sh /usr/local/bin/rcssserver3d-entrypoint
ENV PATH=${PREFIX}/bin:${PATH} \
    LD_LIBRARY_PATH=${PREFIX}/lib/simspark:${PREFIX}/lib/rcssserver3d \
    RCSS_PREFIX=${PREFIX} \
    RCSS_MODE=sync \
    RCSS_RULES=trial
# Stop the image build here, not at the first run, when a run-time library is missing.
RUN chmod 0755 /usr/local/bin/rcssserver3d-entrypoint \
    && missing=$(find "$PREFIX/bin" "$PREFIX/lib" -type f \( -perm -u+x -o -name '*.so*' \) \
                 -exec ldd {} + 2>/dev/null | grep 'not found' | sort -u) \
    && if [ -n "$missing" ]; then echo "missing run-time libraries:" "$missing"; exit 1; fi
USER rcss
WORKDIR /home/rcss
# Agents (3100) and monitors (3200), on every interface of the container.
EXPOSE 3100 3200
# The entry point stays PID 1 and turns docker stop's SIGTERM into the SIGINT the server
# needs to end cleanly (see the script).
ENTRYPOINT ["/usr/local/bin/rcssserver3d-entrypoint"]
