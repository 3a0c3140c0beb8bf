#!/usr/bin/env bash
# Tools the figure/animation/replay tests (tests/viz) need beyond the package itself:
#   - Chromium (Debian packages chromium + chromium-driver) for the replay page tests;
#   - Playwright (Python client only: it drives the system Chromium; never run
#     `playwright install`, which would download a browser build of its own);
#   - imageio-ffmpeg (the 'viz' extra: an ffmpeg binary inside a PyPI wheel) for MP4.
# Called by .ci/run inside its virtual environment; safe to run twice.
set -euo pipefail
if ! command -v chromium >/dev/null 2>&1; then
  SUDO=""
  if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends chromium chromium-driver
fi
python3 -m pip install -q "playwright>=1.40" "imageio-ffmpeg>=0.5"
chromium --version
