#!/usr/bin/env bash
# Installs everything puppet needs on a fresh Debian machine: system libraries
# (PortAudio for sounddevice, Mesa EGL/OSMesa for offscreen rendering, ffmpeg
# for video, Xvfb for window screenshots) and a virtualenv in .venv with the
# package, its test tools and the CPU training extras.
set -euo pipefail
cd "$(dirname "$0")/.."
APT_PACKAGES="libportaudio2 libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libglu1-mesa xvfb"
if ! dpkg -s $APT_PACKAGES >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q $APT_PACKAGES
fi
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
. .venv/bin/activate
python -m pip install -q --upgrade pip
# CPU torch first (the file lies on disk here), so nothing pulls a CUDA build.
python -m pip install -q "torch==2.13.0"
python -m pip install -q -e ".[test,train]"
echo "setup done: $(python -c 'import mujoco, onnxruntime, zenoh, pygame; print("mujoco", mujoco.__version__)')"
