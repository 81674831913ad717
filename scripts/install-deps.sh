#!/usr/bin/env bash
# Installs every package contactd needs to build, test, benchmark and demo.
# Idempotent: when everything is present it changes nothing and returns at once.
# Needs root (or sudo) only when something is missing.
set -euo pipefail

APT_PACKAGES=(
  build-essential pkg-config make
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev   # LCM (pkg-config lcm needs glib)
  libjchart2d-java default-jdk-headless              # lcm-spy and the Java types jar
  libeigen3-dev libccd-dev
  libtinyxml2-dev libassimp-dev                      # the core's URDF (XML) and mesh readers
  liburdfdom-dev                                     # an independent URDF reader for the tests
  libyaml-dev libcyaml-dev libsystemd-dev systemd
  libsodium-dev                                      # HMAC-SHA256 of signed commands
  check
  can-utils iproute2 kmod user-mode-linux            # SocketCAN tools, the vcan test bed
  dpkg-dev debhelper dh-python lintian mmdebstrap    # make deb, and the service test's clean Debian root
  clang libclang-rt-14-dev                           # libFuzzer targets
  clang-format                                       # make format, make format-check
  python3 python3-pip
  chromium                                           # contactd-view's browser test (headless)
)
PY_MODULES=(cantools lcm numpy matplotlib mcap canopen)  # import names = PyPI names here
                                                     # (canopen: contactd-canopen, the CiA 402 simulator)

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@";
  elif command -v sudo >/dev/null; then sudo "$@";
  else echo "install-deps: need root to run: $*" >&2; exit 1; fi
}

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The python3 on PATH may not be Debian's (pyenv on these machines), so Python
# modules come from pip for whichever interpreter runs the tools.
PY=${PYTHON:-python3}
pymissing=()
for m in "${PY_MODULES[@]}"; do
  "$PY" -c "import $m" 2>/dev/null || pymissing+=("$m")
done
# PyYAML (import name yaml): the tools read the configuration's lcm: and contact: sections.
"$PY" -c "import yaml" 2>/dev/null || pymissing+=("PyYAML")
# Pinocchio (PyPI "pin", import name pinocchio): the core tests' independent
# rigid-body reference.
"$PY" -c "import pinocchio" 2>/dev/null || pymissing+=("pin")
# trimesh (+ rtree for its ray queries, pycollada for COLLADA): the independent ray-mesh reference of
# the mesh localization tests; example-robot-data: the published robot
# descriptions (URDFs and meshes) the tests load unmodified.
"$PY" -c "import trimesh, rtree, collada" 2>/dev/null || pymissing+=("trimesh" "rtree" "pycollada")
"$PY" -c "import os, sys, sysconfig; sys.exit(not os.path.isdir(os.path.join(
  sysconfig.get_paths()['purelib'], 'cmeel.prefix/share/example-robot-data')))" 2>/dev/null || pymissing+=("example-robot-data")
# contactd-export: Foxglove's protobuf schemas and the MCAP protobuf writer.
"$PY" -c "import foxglove_schemas_protobuf" 2>/dev/null || pymissing+=("foxglove-schemas-protobuf")
"$PY" -c "import mcap_protobuf" 2>/dev/null || pymissing+=("mcap-protobuf-support")
# contactd-export --rrd: the Rerun SDK, pinned (its recordings' format follows its version).
"$PY" -c "import rerun, sys; sys.exit(rerun.__version__ != '0.41.0')" 2>/dev/null || pymissing+=("rerun-sdk==0.41.0")
if [ ${#pymissing[@]} -gt 0 ]; then
  echo "install-deps: pip installing ${pymissing[*]} for $PY"
  "$PY" -m pip install -q --disable-pip-version-check "${pymissing[@]}" 2>/dev/null ||
    "$PY" -m pip install -q --disable-pip-version-check --break-system-packages "${pymissing[@]}"
fi

# contactd-view: Node.js 20 or newer (playwright-core needs it) with npm, then
# the page's libraries and the browser test's driver from npm, at the versions
# of tools/view/package-lock.json, into build/view/node_modules (nothing is
# fetched at run time). Debian bookworm's nodejs is 18: a machine without a
# newer one gets it and is told that the browser test needs 20.
if ! command -v npm >/dev/null; then
  echo "install-deps: installing nodejs npm"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends nodejs npm
fi
node_major=$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)
[ "$node_major" -ge 20 ] ||
  echo "install-deps: Node.js $(node --version 2>/dev/null) is older than 20: contactd-view works, its browser test's driver (playwright-core) does not" >&2
"$(dirname "$0")/../tools/view/install-js.sh"

# The corpus of real DBC files the DBC cross-check reads (cantools' test
# databases and the opendbc vehicle databases, pinned, from PyPI through pip).
PYTHON="$PY" "$(dirname "$0")/fetch-dbc-corpus.sh" >/dev/null
