#!/usr/bin/env sh
# Fetches MuJoCo's shared library for the optional `mujoco` engine of mcplan-sim
# (DESIGN.md §6): libmujoco.so.3.17.0 from the PyPI wheel mujoco==3.17.0, through pip.
# Never mujoco-rs's auto-download. The default build and CI never need this.
#
#   scripts/fetch_mujoco.sh [DIR]        (default DIR: target/mujoco)
#   export MUJOCO_DYNAMIC_LINK_DIR=$PWD/target/mujoco LD_LIBRARY_PATH=$PWD/target/mujoco
#   cargo test -p mcplan-sim --features mujoco
set -eu
version=3.17.0
dir="${1:-target/mujoco}"
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
if [ ! -f "$dir/libmujoco.so.$version" ]; then
    tmp="$(mktemp -d)"
    trap 'rm -rf "$tmp"' EXIT
    python3 -m pip download --quiet --no-deps --only-binary=:all: "mujoco==$version" -d "$tmp"
    wheel="$(ls "$tmp"/mujoco-"$version"-*.whl | head -n 1)"
    python3 - "$wheel" "$dir" "$version" <<'PY'
import sys, zipfile
wheel, out, version = sys.argv[1:]
name = f"mujoco/libmujoco.so.{version}"
with zipfile.ZipFile(wheel) as z, open(f"{out}/libmujoco.so.{version}", "wb") as f:
    f.write(z.read(name))
PY
fi
ln -sf "libmujoco.so.$version" "$dir/libmujoco.so"
ln -sf "libmujoco.so.$version" "$dir/libmujoco.so.3"
echo "export MUJOCO_DYNAMIC_LINK_DIR=$dir LD_LIBRARY_PATH=$dir\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
