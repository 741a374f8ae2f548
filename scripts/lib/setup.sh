# Shared setup for scripts/demo and scripts/test: installs missing Debian packages (as root or with
# sudo), then configures and builds with a CMake preset. Source it; it sets MPSCAVE_BUILD_DIR.

# Debian packages the build needs (Debian 12).
MPSCAVE_PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libsuitesparse-dev libtbb-dev
  nlohmann-json3-dev libcli11-dev
  libopenvdb-dev libboost-dev libboost-iostreams-dev
  libepoxy-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libpng-dev libassimp-dev
  libglfw3-dev libx11-dev libxrandr-dev libglx-dev xvfb xauth xdotool zlib1g-dev libopenxr-dev openxr-layer-corevalidation
  libgtest-dev libbenchmark-dev
)

mpscave_install_packages() {
  local missing=()
  for p in "${MPSCAVE_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "mpscave: installing missing Debian packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
      sudo=(sudo)
    else
      echo "mpscave: missing packages ${missing[*]}; run as root or install them: apt-get install ${missing[*]}" >&2
      return 1
    fi
  fi
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# mpscave_build PRESET [TARGET...]: configure (once) and build.
mpscave_build() {
  local preset=$1
  shift
  MPSCAVE_BUILD_DIR="$MPSCAVE_ROOT/build/$preset"
  cmake --preset "$preset" -S "$MPSCAVE_ROOT" >/dev/null
  # Two cores and OpenVDB-sized translation units ahead: keep to the machine's cores.
  cmake --build "$MPSCAVE_BUILD_DIR" --parallel "$(nproc)" "$@"
}
