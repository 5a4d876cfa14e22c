#!/usr/bin/env bash
# Checks install-deps.sh's run-time sets against the binaries each must run:
# the runtime set holds no build, test, window or LibTorch package, and every library a
# binary loads comes from a package in its set (or from the C and C++
# runtimes every Debian system has).
#   check_runtime_deps.sh INSTALL_DEPS_SH SET BINARY... [--set SET BINARY...]
set -euo pipefail
script=$1
shift
libraries=$(ldconfig -p)
status=0
for pkg in $(bash "$script" --list runtime); do
  case $pkg in
    *-dev|cmake|build-essential|pkg-config|catch2|xvfb|xdotool|chromium|fastddsgen|cyclonedds-*)
      echo "the runtime set holds the build or test package $pkg"; status=1 ;;
    *highgui*|libqt*|libspnav*|libgtk*|libtorch*)
      echo "the runtime set holds $pkg, which only a module needs"; status=1 ;;
  esac
done
set_name=$1
shift
packages=$(bash "$script" --list "$set_name")
for binary in "$@"; do
  if [ "$binary" = --set ]; then
    set_name=next
    continue
  fi
  if [ "$set_name" = next ]; then
    set_name=$binary
    packages=$(bash "$script" --list "$set_name")
    continue
  fi
  if [ ! -f "$binary" ]; then
    echo "$binary is missing"; status=1; continue
  fi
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
    if ! grep -qx "$pkg" <<< "$packages"; then
      echo "$binary needs $lib from $pkg, which the $set_name set lacks"; status=1
    fi
  done
done
exit $status
