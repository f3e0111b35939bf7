#!/bin/sh
# Installs what sbv needs to build and test from Debian 12's packages.
# Run as root. Does nothing if everything is already installed.
set -eu
pkgs="cmake g++ make pkg-config libembree-dev libglm-dev libopenimageio-dev openimageio-tools
libtinygltf-dev nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev libtbb-dev
clang libclang-rt-14-dev python3 python3-jsonschema chromium snakemake
slurm-wlm munge python3-dev pybind11-dev python3-numpy
libepoxy-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libboost-dev
blender libxml2-utils python3-pytest python3-yaml
python3-venv python3-pip python3-setuptools python3-wheel mkdocs"
missing=""
for p in $pkgs; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
# Node.js and npm run the Khronos glTF-Validator test. A machine may have
# them from elsewhere (a nodejs package that bundles npm conflicts with
# Debian's npm): only ask Debian for what is not on the PATH.
command -v node >/dev/null 2>&1 || missing="$missing nodejs"
command -v npm >/dev/null 2>&1 || missing="$missing npm"
if [ -n "$missing" ]; then
  echo "installing:$missing"
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing
fi
