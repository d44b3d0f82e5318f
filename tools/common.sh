# shellcheck shell=bash
# The shell helpers the tools/ scripts share: sourced, not run.
#
# Sets repo (the repository) and build (the default build tree: HMC_BUILD_DIR, else
# build/release); a script's --build option may change build afterwards.
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC2034  # used by the scripts that source this file
build="${HMC_BUILD_DIR:-$repo/build/release}"

# need_built NAME BUILD PATH...: exits 2, naming the first BUILD/PATH that is not an executable
# and how to build it. NAME is the calling script's, for the message.
need_built() {
  local name=$1 tree=$2 path
  shift 2
  for path in "$@"; do
    [[ -x $tree/$path ]] || {
      echo "$name: $tree/$path is missing; build first (cmake --preset release &&" \
        "cmake --build --preset release -j2), or point HMC_BUILD_DIR or --build at your build" \
        "tree" >&2
      exit 2
    }
  done
}
