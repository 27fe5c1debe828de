#!/usr/bin/env bash
# Installs the Debian packages legik needs that are not yet on this machine (idempotent).
# Usage: tools/setup.sh [--test]   (--test adds what the test suite needs on top of the build)
set -euo pipefail

packages=(build-essential cmake ninja-build pkg-config ccache
          libboost-dev libeigen3-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libcli11-dev
          libgtest-dev libgmock-dev libbenchmark-dev liborocos-kdl-dev libnats-dev)
if [[ "${1:-}" == "--test" ]]; then
  packages+=(python3 python3-websockets python3-liblo liblo-tools chromium clang libclang-rt-14-dev nodejs strace iproute2 util-linux nats-server)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The dashboard browser test's playwright-core (tests/web, pinned by its package-lock.json; it
# drives Debian's chromium and downloads no browser).
install_web_test_deps() {
  local web
  web="$(cd "$(dirname "$0")/.." && pwd)/tests/web"
  if [[ -f "$web/node_modules/playwright-core/package.json" ]] || ! command -v npm >/dev/null; then
    return 0
  fi
  echo "legik setup: npm ci in tests/web"
  (cd "$web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
}

if ((${#missing[@]} == 0)); then
  if [[ "${1:-}" == "--test" ]]; then install_web_test_deps; fi
  exit 0
fi

echo "legik setup: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
if [[ "${1:-}" == "--test" ]]; then install_web_test_deps; fi
