#!/bin/bash
# A Python venv whose `cyclonedds` binding (0.10.2, built from source) runs on Debian's
# Cyclone DDS 0.10 (libddsc0debian, the one ROS 2 Humble's rmw_cyclonedds uses, with its
# security plugins), for the secured interop tests. Needs cyclonedds-dev and python3-dev
# (.ci/run installs them). usage: cyclone010_venv.sh DIR; prints DIR/bin/python.
set -eu
dir="$1"
stamp="$dir/installed-cyclonedds-0.10.2"
# Test binaries run in parallel: one builds, the others wait for it.
mkdir -p "$(dirname "$dir")"
exec 9>"$dir.lock"
flock 9
if [ -x "$dir/bin/python" ] && [ -f "$stamp" ]; then echo "$dir/bin/python"; exit 0; fi
lib="$(dirname "$(realpath "$(ls /usr/lib/*/libddsc.so | head -1)")")"
[ -f /usr/include/dds/dds.h ] && [ -d "$lib" ] || { echo "cyclone010_venv: Debian's cyclonedds-dev is not installed" >&2; exit 1; }
# The binding's build looks for CYCLONEDDS_HOME/{include,lib,bin}; Debian spreads them out.
home="$dir/cyclonedds-home"
mkdir -p "$home"
ln -sfn /usr/include "$home/include"
ln -sfn "$lib" "$home/lib"
ln -sfn /usr/bin "$home/bin"
python3 -m venv "$dir" >&2
CYCLONEDDS_HOME="$home" "$dir/bin/pip" install --quiet --disable-pip-version-check \
  --no-binary cyclonedds cyclonedds==0.10.2 numpy >&2
touch "$stamp"
echo "$dir/bin/python"
