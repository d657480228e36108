#!/usr/bin/env bash
# Installs the Debian 12 packages asapp needs to build, test and plot, if any is missing.
# Runs apt-get directly as root, through sudo otherwise. Safe to run repeatedly.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libsuitesparse-dev libspectra-dev
  libopenmpi-dev openmpi-bin
  mpich libmpich-dev
  liblcm-dev liblcm-bin libssl-dev
  libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev
  python3-matplotlib python3-numpy iproute2
)

# mpich (for the MPICH build check, scripts/check-mpich.sh) must not take over the default MPI.
keep_openmpi_default() {
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  if [ -e /usr/bin/mpicc.openmpi ] && [ "$(readlink -f /etc/alternatives/mpi)" != /usr/bin/mpicc.openmpi ]; then
    $sudo update-alternatives --set mpi /usr/bin/mpicc.openmpi
  fi
  if [ -e /usr/bin/mpirun.openmpi ] && [ "$(readlink -f /etc/alternatives/mpirun)" != /usr/bin/mpirun.openmpi ]; then
    $sudo update-alternatives --set mpirun /usr/bin/mpirun.openmpi
  fi
}

# One dpkg-query for the whole list; system settings are touched only after an install.
missing=()
# dpkg-query exits 1 when a package is unknown to dpkg (a fresh machine): that is an answer, not an error.
installed="$( (dpkg-query -W -f='${Package} ${Status}\n' "${PACKAGES[@]}" 2>/dev/null || true) | awk '/install ok installed/ {print $1}')"
for p in "${PACKAGES[@]}"; do
  grep -qx "$p" <<<"$installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "asapp: installing missing Debian packages: ${missing[*]}" >&2
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
keep_openmpi_default
