#!/usr/bin/env bash
# Checks the toolchain before anything is built, and says in a sentence what is missing:
#   always:       Python >= 3.11 with venv and ensurepip ($PYTHON), CMake, a C++17 compiler;
#   with --tests: GoogleTest too.
# As root with apt-get it installs the missing Debian packages; otherwise it says what to run.
set -euo pipefail
PYTHON="${PYTHON:-python3}"
tests=0
[ "${1:-}" = "--tests" ] && tests=1
missing=()
problems=()

if ! command -v "$PYTHON" >/dev/null 2>&1; then
  problems+=("no Python interpreter '$PYTHON' (install Python 3.11, or run make PYTHON=/path/to/python3.11)")
elif ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  problems+=("$("$PYTHON" -V 2>&1) is too old: forceguide needs Python >= 3.11 (3.11 is the tested one); run make PYTHON=/path/to/python3.11")
elif ! "$PYTHON" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  missing+=(python3-venv)
fi
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
if ! command -v c++ >/dev/null 2>&1 && ! command -v g++ >/dev/null 2>&1 && ! command -v clang++ >/dev/null 2>&1; then
  missing+=(g++)
elif ! printf 'int main() { return __cplusplus >= 201703L ? 0 : 1; }\n' | \
     "$(command -v c++ || command -v g++ || command -v clang++)" -std=c++17 -x c++ -o /dev/null - >/dev/null 2>&1; then
  problems+=("the C++ compiler cannot build C++17: install g++ >= 8 or clang++ >= 7")
fi
if [ "$tests" -eq 1 ] && ! ls /usr/lib/*/cmake/GTest/GTestConfig.cmake /usr/lib/cmake/GTest/GTestConfig.cmake \
       /usr/local/lib/cmake/GTest/GTestConfig.cmake >/dev/null 2>&1; then
  missing+=(libgtest-dev)
fi

if [ ${#problems[@]} -gt 0 ]; then
  printf 'forceguide cannot be built here: %s\n' "${problems[@]}" >&2
  exit 1
fi
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing ${missing[*]} from Debian's packages"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
else
  echo "forceguide needs ${missing[*]}, which are missing: install them (e.g. sudo apt-get install ${missing[*]}) and run make again" >&2
  exit 1
fi
