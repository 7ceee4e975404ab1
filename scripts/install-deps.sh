#!/usr/bin/env bash
# Installs what ProbeTool needs from Debian's packages, only what is missing, so a warm
# machine skips it. OpenCV comes by module, not the whole of libopencv-dev.
set -euo pipefail

packages=(
  build-essential cmake pkg-config python3
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-calib3d-dev
  libopencv-videoio-dev libopencv-photo-dev
  libapriltag-dev libceres-dev libmrcal-dev mrcal libopenexr-dev nlohmann-json3-dev
  libglfw3 libglfw3-dev libgl1-mesa-dri xvfb xauth
  libgtest-dev libbenchmark-dev
  libexiv2-dev libraw-dev libtiff-dev libjpeg-dev
  # make check-sanitizers / make fuzz: Clang, its sanitizer runtimes and libFuzzer; libomp
  # because LibRaw's pkg-config asks for -fopenmp, which Clang links as libomp.
  clang libclang-rt-14-dev libfuzzer-14-dev libomp-14-dev
  blender-data opencv-doc
  graphviz  # scripts/dependency-graph.sh draws docs/images/dependencies-*.png
  # CliProcessTests: setpriv runs the CLI as root without capabilities (a folder's mode bits then
  # hold); env --default-signal starts it with SIGINT not ignored.
  util-linux coreutils
  # The native suites' *UnderACommaLocale tests run as a host app with a decimal comma would.
  locales
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${#missing[@]} Debian packages: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" > /tmp/probetool-apt.log 2>&1 || {
    echo "install-deps: apt-get failed; the last lines of /tmp/probetool-apt.log:" >&2
    tail -20 /tmp/probetool-apt.log >&2
    exit 1
  }
fi

# de_DE.UTF-8 for those tests (Debian's locales package generates none by itself).
if ! locale -a 2>/dev/null | grep -qix 'de_DE.utf8'; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "install-deps: generating the de_DE.UTF-8 locale"
  $sudo localedef -i de_DE -f UTF-8 de_DE.UTF-8
fi

command -v dotnet > /dev/null || { echo "install-deps: the .NET SDK (dotnet) is not on PATH; install it first" >&2; exit 1; }
