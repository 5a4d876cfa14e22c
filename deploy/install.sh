#!/usr/bin/env bash
# Installs armada on a host from a build tree: the executable, the shared
# configuration, /etc/armada (site files are kept when present), the systemd
# units and targets, the armada user and the documentation. Idempotent: a
# second run changes nothing a first one did not. --uninstall removes what an
# install wrote (site configuration and data stay unless --purge).
#
#   sudo deploy/install.sh                       # after cmake --build build
#   sudo deploy/install.sh --uninstall [--purge]
#   deploy/install.sh --prefix DIR/usr --sysconfdir DIR/etc --localstatedir DIR/var --no-system
#                                                # a staging tree, no user, no systemctl
set -euo pipefail

prefix=/usr
sysconfdir=/etc
localstatedir=/var
build_dir="$(cd "$(dirname "$0")/.." && pwd)/build"
uninstall=0
purge=0
system=1

usage() {
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  echo "options: --prefix P --sysconfdir D --localstatedir D --build-dir B --no-system --uninstall --purge"
}

while [ $# -gt 0 ]; do
  case "$1" in
    --prefix) prefix="$2"; shift 2 ;;
    --sysconfdir) sysconfdir="$2"; shift 2 ;;
    --localstatedir) localstatedir="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --no-system) system=0; shift ;;
    --uninstall) uninstall=1; shift ;;
    --purge) purge=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "install.sh: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done

source_dir="$(cd "$(dirname "$0")/.." && pwd)"
etc="$sysconfdir/armada"
state="$localstatedir/lib/armada"
units="$prefix/lib/systemd/system"
manifest="$prefix/share/armada/install-manifest.txt"
site_files=(float.yaml dispatch.yaml record.yaml robot.yaml operator.yaml lan.xml discovery-client.xml)
product_files=(qos.xml loopback.xml)

log() { echo "install.sh: $*"; }

systemctl_if_running() {
  if [ "$system" = 1 ] && [ -d /run/systemd/system ]; then
    systemctl "$@" || true
  fi
}

if [ "$uninstall" = 1 ]; then
  if [ ! -f "$manifest" ]; then
    echo "install.sh: nothing to uninstall ($manifest is missing)" >&2
    exit 1
  fi
  systemctl_if_running stop 'armada-robot@*.service'
  for unit in $(grep -o 'armada[^/]*\.\(service\|target\)$' "$manifest" | grep -v '@' || true); do
    systemctl_if_running disable --now "$unit"
  done
  while read -r file; do
    rm -f "$file"
  done < "$manifest"
  rm -f "$manifest"
  rmdir "$prefix"/lib*/armada "$prefix"/lib/*/armada 2>/dev/null || true
  rmdir "$prefix/share/armada/config/scenes" "$prefix/share/armada/config" "$prefix/share/armada" \
    "$prefix/share/doc/armada/examples/python" "$prefix/share/doc/armada/examples/backend_plugin" \
    "$prefix/share/doc/armada/examples" "$prefix/share/doc/armada" 2>/dev/null || true
  if [ "$purge" = 1 ]; then
    rm -rf "$etc" "$state"
    log "removed $etc and $state"
  else
    log "kept the site configuration $etc and the data $state (--purge removes them)"
  fi
  systemctl_if_running daemon-reload
  log "uninstalled"
  exit 0
fi

binary="$build_dir/bin/armada"
if [ ! -x "$binary" ]; then
  echo "install.sh: $binary is missing: build first (cmake -S . -B build && cmake --build build)" >&2
  exit 1
fi

installed=()
put() {  # put MODE SOURCE TARGET: copy when different, remember it
  install -D -m "$1" "$2" "$3.new"
  if cmp -s "$3.new" "$3" 2>/dev/null; then rm -f "$3.new"; else mv -f "$3.new" "$3"; fi
  installed+=("$3")
}

put 0755 "$binary" "$prefix/bin/armada"
# The modules (the window apps, LibTorch's policy engine), where the executable looks for them: the same
# place relative to bin/ as in the build.
for module in "$build_dir"/lib*/armada/*.so "$build_dir"/lib/*/armada/*.so; do
  if [ -f "$module" ]; then put 0644 "$module" "$prefix/${module#"$build_dir"/}"; fi
done
for file in "$source_dir"/config/*; do
  if [ -f "$file" ]; then put 0644 "$file" "$prefix/share/armada/config/$(basename "$file")"; fi
done
for scene in "$source_dir"/config/scenes/*.xml; do
  put 0644 "$scene" "$prefix/share/armada/config/scenes/$(basename "$scene")"
done
for doc in "$source_dir"/README.md "$source_dir"/LICENSE "$source_dir"/docs/*.md; do
  put 0644 "$doc" "$prefix/share/doc/armada/$(basename "$doc")"
done
# `import armada` for Python policy processes and arm drivers, and the examples (docs/connect-your-robot.md).
for module in "$build_dir"/python/armada*.so; do
  if [ -f "$module" ]; then put 0644 "$module" "$prefix/lib/python3/dist-packages/$(basename "$module")"; fi
done
for example in "$source_dir"/examples/python/*.py "$source_dir"/examples/backend_plugin/*; do
  put 0644 "$example" "$prefix/share/doc/armada/examples/$(basename "$(dirname "$example")")/$(basename "$example")"
done

# /etc/armada: the product's QoS and loopback profile are replaced; a site's own files are kept.
install -d -m 0755 "$etc"
for file in "${product_files[@]}"; do
  put 0644 "$source_dir/config/$file" "$etc/$file"
done
for file in "${site_files[@]}"; do
  if [ ! -e "$etc/$file" ]; then
    install -m 0644 "$source_dir/config/$file" "$etc/$file"
    log "wrote $etc/$file (edit it for this host)"
  fi
done
if [ ! -e "$etc/environment" ]; then
  printf '%s\n' "# Environment of every armada service, e.g. the Discovery Server:" \
    "# ROS_DISCOVERY_SERVER=192.168.1.10:11811" \
    "# This host's DDS Security identity (deploy/security/make-credentials.sh, docs/deploy.md);" \
    "# the lan and discovery-client profiles refuse to start without one:" \
    "# ARMADA_DDS_IDENTITY=/etc/armada/security/<id>" \
    "# or, with no DDS Security (anyone on the network can read and steer the fleet):" \
    "# ARMADA_DDS_INSECURE=1" > "$etc/environment"
fi

# Units, with this installation's paths.
staging="$(mktemp -d)"
trap 'rm -rf "$staging"' EXIT
for unit in "$source_dir"/deploy/systemd/*.service "$source_dir"/deploy/systemd/*.target; do
  sed -e "s|/usr/bin/armada|$prefix/bin/armada|g" \
      -e "s|/etc/armada|$etc|g" \
      -e "s|/var/lib/armada|$state|g" \
      -e "s|/usr/share/doc/armada|$prefix/share/doc/armada|g" \
      "$unit" > "$staging/$(basename "$unit")"
  put 0644 "$staging/$(basename "$unit")" "$units/$(basename "$unit")"
done
put 0644 "$source_dir/deploy/systemd/armada.sysusers" "$prefix/lib/sysusers.d/armada.conf"

install -d -m 0750 "$state"
if [ "$system" = 1 ]; then
  if command -v systemd-sysusers > /dev/null; then
    systemd-sysusers "$prefix/lib/sysusers.d/armada.conf"
  elif ! id armada > /dev/null 2>&1; then
    useradd --system --home-dir "$state" --shell /usr/sbin/nologin armada
  fi
  chown armada:armada "$state"
fi

printf '%s\n' "${installed[@]}" | sort -u > "$staging/manifest"
install -d "$(dirname "$manifest")"
cmp -s "$staging/manifest" "$manifest" || install -m 0644 "$staging/manifest" "$manifest"
systemctl_if_running daemon-reload
log "installed armada to $prefix (configuration $etc, data $state, units $units)"
log "enable a host's role, e.g.: systemctl enable --now armada-site-server.target armada-float armada-dispatch armada-record"
