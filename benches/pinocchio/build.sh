#!/usr/bin/env bash
# Builds benches/pinocchio/timings.cpp against the Pinocchio of the `pin` wheel, twice, in parallel:
#   bench/build/pinocchio-timings-shipped  -O3, -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, no -march:
#                                          calls the precompiled libpinocchio_default.so code
#                                          (what the Python bindings run)
#   bench/build/pinocchio-timings-native   -O3 -march=native -DNDEBUG: algorithms compiled from the
#                                          headers for this CPU
# Usage: benches/pinocchio/build.sh [PYTHON]   (default: $PYTHON, else python3)
# A binary newer than timings.cpp and this script is not rebuilt. One variant takes ~4 min of g++.
set -euo pipefail

PY="${1:-${PYTHON:-python3}}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
SRC="$HERE/timings.cpp"
OUT="${TREEDYN_BENCH_BUILD:-$ROOT/bench/build}"
CXX="${CXX:-g++}"

P="$("$PY" -c 'import sysconfig, os; print(os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix"))')" || {
  echo "build.sh: cannot run $PY" >&2; exit 1; }
missing=()
[ -f "$P/include/pinocchio/config.hpp" ] || missing+=("Pinocchio headers ($P/include/pinocchio; pip install pin)")
[ -f "$P/lib/libpinocchio_default.so" ] || missing+=("libpinocchio_default.so ($P/lib; pip install pin)")
[ -f "$P/include/eigen3/Eigen/Core" ] || missing+=("Eigen headers ($P/include/eigen3; pip install cmeel-eigen)")
[ -f "$P/include/urdfdom_headers/urdf_model/model.h" ] || missing+=("urdfdom headers ($P/include/urdfdom_headers; pip install cmeel-urdfdom-headers)")
[ -f "$P/include/boost/version.hpp" ] || missing+=("Boost headers ($P/include/boost; pip install cmeel-boost)")
if [ ${#missing[@]} -gt 0 ]; then
  echo "build.sh: cannot build the Pinocchio benchmark, missing in the wheel prefix of $PY:" >&2
  printf '  - %s\n' "${missing[@]}" >&2
  exit 1
fi

# the urdfdom-headers version the wheel was built against (its CMake export), 3.0.0 for pin 4.1
TARGETS="$P/lib/cmake/pinocchio/pinocchioTargets.cmake"
URDF_DEFS=()
[ -f "$TARGETS" ] && mapfile -t URDF_DEFS < <(grep -o 'PINOCCHIO_URDFDOM_HEADERS_[A-Z]*_VERSION=[0-9]*' "$TARGETS" | sort -u | sed 's/^/-D/')
[ ${#URDF_DEFS[@]} -eq 3 ] || URDF_DEFS=(-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0)
PIN_VERSION="$(sed -n 's/^# *define PINOCCHIO_VERSION "\(.*\)"/\1/p' "$P/include/pinocchio/config.hpp")"
case "$PIN_VERSION" in 4.*) ;; *) echo "build.sh: warning: Pinocchio $PIN_VERSION, this benchmark was written for 4.1" >&2 ;; esac

mkdir -p "$OUT"
COMMON=(-std=c++17 -DNDEBUG
  -I"$P/include" -I"$P/include/pinocchio/deprecated" -I"$P/include/eigen3"
  -I"$P/include/urdfdom_headers" -I"$P/include/urdfdom"
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM "${URDF_DEFS[@]}"
  -Wno-stringop-overread -Wno-array-bounds -Wno-deprecated-declarations)
LINK=(-L"$P/lib" -Wl,-rpath,"$P/lib" -lpinocchio_parsers -lpinocchio_default)
SHIPPED_FLAGS=(-O3 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
# same Eigen alignment ABI as the wheel's baseline x86-64 build, so that the Model built by
# libpinocchio_parsers.so can be used and freed here
NATIVE_FLAGS=(-O3 -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MAX_STATIC_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1)

# flags recorded for the report
{
  echo "common: ${COMMON[*]//$P/\$P}"
  echo "link: ${LINK[*]//$P/\$P}"
  echo "shipped: ${SHIPPED_FLAGS[*]}"
  echo "native: ${NATIVE_FLAGS[*]}"
  echo "cxx: $($CXX --version | head -1); Pinocchio $PIN_VERSION"
} > "$OUT/pinocchio-flags.txt"

build() { # variant flags...
  local variant="$1"; shift
  local bin="$OUT/pinocchio-timings-$variant"
  if [ -x "$bin" ] && [ "$bin" -nt "$SRC" ] && [ "$bin" -nt "${BASH_SOURCE[0]}" ]; then
    echo "build.sh: $bin is up to date" >&2
    return 0
  fi
  echo "build.sh: compiling $bin ($*)" >&2
  local t0=$SECONDS
  "$CXX" "${COMMON[@]}" "$@" "$SRC" -o "$bin.tmp" "${LINK[@]}" 2> "$OUT/pinocchio-timings-$variant.log" || {
    echo "build.sh: compiling the $variant variant failed, see $OUT/pinocchio-timings-$variant.log:" >&2
    tail -20 "$OUT/pinocchio-timings-$variant.log" >&2
    return 1
  }
  mv "$bin.tmp" "$bin"
  echo "build.sh: $bin built in $((SECONDS - t0)) s" >&2
}

build shipped "${SHIPPED_FLAGS[@]}" & pid1=$!
build native "${NATIVE_FLAGS[@]}" & pid2=$!
rc=0
wait $pid1 || rc=1
wait $pid2 || rc=1
exit $rc
