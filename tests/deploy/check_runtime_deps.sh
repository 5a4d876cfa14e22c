#!/usr/bin/env bash
# Checks install-deps.sh's runtime set against an executable: it holds no
# build or test package, and every library the executable loads comes from a
# package in it (or from the C and C++ runtimes every Debian system has).
#   check_runtime_deps.sh INSTALL_DEPS_SH EXECUTABLE...
set -euo pipefail
script=$1
shift
runtime=$(bash "$script" --list runtime)
libraries=$(ldconfig -p)
status=0
for pkg in $runtime; do
  case $pkg in
    *-dev|cmake|build-essential|pkg-config|catch2|xvfb|xdotool|chromium|fastddsgen|cyclonedds-*)
      echo "the runtime set holds the build or test package $pkg"; status=1 ;;
  esac
done
for binary in "$@"; do
  for lib in $(readelf -d "$binary" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    path=$(awk -v l="$lib" '$1 == l && !found {print $NF; found = 1}' <<< "$libraries")
    if [ -z "$path" ]; then
      echo "$binary needs $lib, which this machine does not have"; status=1; continue
    fi
    real=$(readlink -f "$path")
    # Merged /usr: dpkg may know the file under /lib.
    pkg=$( (dpkg -S "$real" 2>/dev/null || dpkg -S "${real#/usr}" 2>/dev/null) | head -n 1 | cut -d: -f1) || true
    case $pkg in libc6|libstdc++6|libgcc-s1) continue ;; esac
    if [ -z "$pkg" ]; then
      echo "$binary needs $lib ($real), which no package owns"; status=1; continue
    fi
    if ! grep -qx "$pkg" <<< "$runtime"; then
      echo "$binary needs $lib from $pkg, which the runtime set lacks"; status=1
    fi
  done
done
exit $status
