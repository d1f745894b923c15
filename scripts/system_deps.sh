#!/usr/bin/env bash
# Installs the Debian packages the project uses when they are missing: graphviz (`dot`, to render
# the Drake diagram) and chromium (headless replay test). Failure to install is not fatal: the
# tests that need these programs skip with a reason.
set -u
need=()
command -v dot >/dev/null 2>&1 || need+=(graphviz)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
[ ${#need[@]} -eq 0 ] && exit 0
SUDO=""
[ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && SUDO="sudo"
echo "installing Debian packages: ${need[*]}"
if ! ($SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}") >/tmp/srhc-apt.log 2>&1; then
  echo "warning: could not install ${need[*]} (see /tmp/srhc-apt.log); dependent tests will skip"
fi
exit 0
