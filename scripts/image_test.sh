#!/usr/bin/env bash
# make image-test: build the service image with podman on this machine and smoke-test it.
#
# 1. installs podman, runc and mmdebstrap (apt) when missing;
# 2. makes, once (cached by tag), a Debian bookworm base with mmdebstrap from this machine's own
#    apt sources and a stand-in tagged python:3.11-slim on it (there is no container registry
#    here; the stand-in carries this machine's CA certificates, so it is for tests only);
# 3. builds the project's Dockerfile unchanged, lending the build this machine's pip
#    configuration and wheel folders read-only (torch's CPU wheel comes from them);
# 4. runs the container read-only on a free loopback port, waits for /readyz, runs
#    `podman healthcheck run`, POSTs the committed sample view and checks the grasps;
# 5. sends SIGTERM and checks a clean exit (0); removes the container (the image stays, tagged
#    sscl-grasp:test, for the next run's layer cache).
# Prints the image size and the cold start to ready; IMAGE_TEST_REPORT=FILE writes them as JSON.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CACHE=${IMAGE_TEST_CACHE:-/var/cache/sscl-image}
IMAGE=localhost/sscl-grasp:test
BASE=localhost/sscl-base:bookworm
STANDIN=localhost/python:3.11-slim
NAME=sscl-image-test-$$
PY=${PYTHON:-$ROOT/.venv/bin/python}
export CONTAINERS_CONF=$ROOT/scripts/podman/containers.conf
started_at=$(date +%s)

say() { echo "image-test: $*"; }
# Without systemd, podman logs an error for each healthcheck timer it cannot make; the check
# itself is run by hand below (`podman healthcheck run`).
quiet_timers() { "$@" 2> >(grep -v "systemd" >&2); }

missing=()
for tool in podman:podman runc:runc mmdebstrap:mmdebstrap; do
  command -v "${tool%%:*}" >/dev/null || missing+=("${tool##*:}")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
mkdir -p "$CACHE"

if ! podman image exists "$BASE"; then
  say "making the bookworm base with mmdebstrap"
  mmdebstrap --quiet --variant=minbase --include=ca-certificates --aptopt='Acquire::Check-Valid-Until "false"' \
    --hook-dir=/usr/share/mmdebstrap/hooks/merged-usr bookworm "$CACHE/base.tar" /etc/apt/sources.list.d/debian.sources
  podman import --quiet "$CACHE/base.tar" "$BASE" >/dev/null
fi
if ! podman image exists "$STANDIN"; then
  say "making the python:3.11-slim stand-in"
  context=$(mktemp -d)
  cp "$ROOT/scripts/podman/standin.Containerfile" "$context/Containerfile"
  cp /etc/ssl/certs/ca-certificates.crt "$context/host-ca-certificates.crt"
  podman build --quiet --pull=never --format docker -t "$STANDIN" "$context" >/dev/null
  rm -rf "$context"
fi

say "building the project's Dockerfile"
mounts=()
for path in /etc/pip.conf /etc/xdg/pip /opt/wheels /opt/pypi /opt/pypi-more; do
  [ -e "$path" ] && mounts+=(-v "$path:$path:ro")
done
# The build runs as root: the host user's pip configuration is root's there too.
[ -e "$HOME/.config/pip/pip.conf" ] && mounts+=(-v "$HOME/.config/pip/pip.conf:/root/.config/pip/pip.conf:ro")
build_started=$(date +%s)
podman build --quiet --pull=never --format docker "${mounts[@]}" \
  --build-arg TORCH_INDEX_URL="${TORCH_INDEX_URL:-file:///opt/wheels}" -t "$IMAGE" "$ROOT" >"$CACHE/build.log" 2>&1 \
  || { tail -30 "$CACHE/build.log"; exit 1; }
build_seconds=$(($(date +%s) - build_started))

port=$("$PY" -c "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
cleanup() { podman rm -f "$NAME" >/dev/null 2>&1 || true; }
trap cleanup EXIT
say "starting the container on 127.0.0.1:$port (read-only root, /tmp in memory)"
run_started=$("$PY" -c "import time; print(time.monotonic())")
quiet_timers podman run -d --name "$NAME" --read-only --tmpfs /tmp -p "127.0.0.1:$port:8000" -e SSCL_API_TOKEN=image-test "$IMAGE" >/dev/null
ready_seconds=$("$PY" - "$port" "$run_started" <<'EOF'
import sys, time, httpx
port, started = int(sys.argv[1]), float(sys.argv[2])
deadline = time.monotonic() + 180
while time.monotonic() < deadline:
    try:
        if httpx.get(f"http://127.0.0.1:{port}/readyz", headers={"Authorization": "Bearer image-test"}, timeout=2).status_code == 200:
            print(f"{time.monotonic() - started:.1f}")
            sys.exit(0)
    except httpx.HTTPError:
        pass
    time.sleep(0.25)
sys.exit("the container did not become ready in 180 s")
EOF
) || { podman logs "$NAME" | tail -20; exit 1; }
say "ready after ${ready_seconds} s"

podman healthcheck run "$NAME" >/dev/null || { say "podman healthcheck run failed"; exit 1; }
say "healthcheck: healthy"

"$PY" - "$port" "$ROOT" <<'EOF'
import sys
from pathlib import Path

from clients.http import GraspClient
from clients.schemas import GraspOptions
from model import SAMPLE_VIEWS
from model.data.views import load_view

port, root = int(sys.argv[1]), Path(sys.argv[2])
view = load_view(sorted(SAMPLE_VIEWS.glob("scene_*_view_*.npz"))[0])
with GraspClient(f"http://127.0.0.1:{port}", token="image-test") as client:
    result = client.grasps_rgbd(view.depth_image, view.color_image, view.intrinsics, GraspOptions())
assert result.grasps and result.instances, "no grasps came back"
print(f"image-test: {len(result.grasps)} grasps on {len(result.instances)} instances from the sample view")
EOF

quiet_timers podman stop --time 30 "$NAME" >/dev/null
exit_code=$(podman inspect --format '{{.State.ExitCode}}' "$NAME")
[ "$exit_code" = 0 ] || { say "exit code $exit_code after SIGTERM"; podman logs "$NAME" | tail -20; exit 1; }
say "SIGTERM: exited 0"

size_bytes=$(podman image inspect --format '{{.Size}}' "$IMAGE")
# The stand-in base (Debian's python3.11 in a venv, with this network's certificates) is not
# python:3.11-slim: the layers the Dockerfile adds are the part a user's image shares.
base_bytes=$(podman image inspect --format '{{.Size}}' "$STANDIN")
total_seconds=$(($(date +%s) - started_at))
say "image $(numfmt --to=si --suffix=B "$size_bytes") ($(numfmt --to=si --suffix=B $((size_bytes - base_bytes))) above the $(numfmt --to=si --suffix=B "$base_bytes") stand-in base), cold start to ready ${ready_seconds} s, build ${build_seconds} s, all ${total_seconds} s"
if [ -n "${IMAGE_TEST_REPORT:-}" ]; then
  printf '{"image_bytes": %s, "base_bytes": %s, "ready_seconds": %s, "build_seconds": %s, "total_seconds": %s}\n' \
    "$size_bytes" "$base_bytes" "$ready_seconds" "$build_seconds" "$total_seconds" >"$IMAGE_TEST_REPORT"
fi
