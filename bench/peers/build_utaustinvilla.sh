#!/usr/bin/env bash
# build_utaustinvilla.sh -- build UT Austin Villa's public C++ base agent (LARG/utaustinvilla3d) for
# bench/peer_agent.py --ut DIR. A development aid: nothing of it belongs in the project.
#
#   build_utaustinvilla.sh SOURCE DIR [SPARK_PREFIX]
#
# SOURCE: a git repository of LARG/utaustinvilla3d (e.g. the one `fetch github:LARG/utaustinvilla3d`
#         gives, a folder ending in .../LARG+utaustinvilla3d/repo); DIR: where to clone and build;
# SPARK_PREFIX: an rcssserver3d install (its rcssnet3D library; default /tmp/simspark073, as
#         ../shared/tools/rcssserver3d/build-0.7.3.sh installs it). Needs cmake, g++, Boost.
# One local change before building: rvdraw/rvdraw.h gives three drawing helpers a default colour
# taken from another parameter (`RVSender::Color c=(RVSender::Color)uNum`), which GCC 12 rejects;
# they get RVSender::MAGENTA instead (drawing only, which the bench never uses).
set -euo pipefail
SRC=${1:?usage: build_utaustinvilla.sh SOURCE DIR [SPARK_PREFIX]}
DIR=${2:?usage: build_utaustinvilla.sh SOURCE DIR [SPARK_PREFIX]}
PREFIX=${3:-/tmp/simspark073}
[ -d "$DIR/.git" ] || git clone -q "$SRC" "$DIR"
cd "$DIR"
sed -i 's/RVSender::Color c=(RVSender::Color)uNum)/RVSender::Color c=RVSender::MAGENTA)/g' rvdraw/rvdraw.h
SPARK_DIR="$PREFIX" cmake . -DCMAKE_PREFIX_PATH="$PREFIX" > cmake.log 2>&1
make -j"$(nproc)" > make.log 2>&1 || { echo "build failed: see $DIR/make.log" >&2; exit 1; }
echo "UT Austin Villa base agent built: $DIR/agentspark (bench/peer_agent.py --ut $DIR)"
