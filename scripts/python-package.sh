#!/usr/bin/env bash
# Builds the Python package `snn4hrl` (a wheel that carries MuJoCo's library, so nothing needs
# LD_LIBRARY_PATH) and installs it into the virtual environment VENV, made if missing; with
# --test, runs the package's tests there against the release binary (target/release/snn4hrl).
#
# Usage: scripts/python-package.sh VENV [--test]     (the Makefile's `python` and `test`)
# The build tools are pinned here; the package itself needs numpy and gymnasium. The tests'
# own packages (pytest, Stable-Baselines3 over PyTorch, TensorBoard) are locked, every one, in
# python/requirements-test.txt. pip keeps no cache: PyTorch's wheels would stay on disk twice.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${1:?usage: scripts/python-package.sh VENV [--test]}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
venv=$(realpath "$venv")
py="$venv/bin/python"
pip=("$py" -m pip install -q --disable-pip-version-check --no-cache-dir)
"${pip[@]}" maturin==1.16.0 patchelf==0.19.3.0 gymnasium==1.4.0 numpy==2.4.6
if [ "${2:-}" = --test ]; then
    # The tests also train a manager with Stable-Baselines3 (PyTorch from PyPI: 4.6 GB installed
    # with its CUDA libraries) and read the runs' event files back with TensorBoard's own reader.
    # pip holds every wheel of one install until it ends, so the CUDA libraries go in first, on
    # their own: the disk's peak is then 5.2 GB, not 7.2 GB.
    if ! "$py" -c 'import importlib.util, sys; sys.exit(importlib.util.find_spec("torch") is None)'; then
        free_mb=$(df -Pm "$venv" | awk 'NR == 2 {print $4}')
        if [ "$free_mb" -lt 6000 ]; then
            echo "python-package: the tests' packages need about 6 GB free to install, and $venv's disk has $((free_mb / 1024)).$((free_mb % 1024 * 10 / 1024)) GB" >&2
            exit 1
        fi
        mapfile -t cuda < <(grep -E '^nvidia-' python/requirements-test.txt)
        "${pip[@]}" --no-deps "${cuda[@]}"
    fi
    "${pip[@]}" --no-deps -r python/requirements-test.txt
fi
# maturin patches its copy of the module in target/maturin; a stale copy fails the next repair.
rm -rf target/maturin target/wheels/snn4hrl-*.whl
# maturin finds patchelf (which puts MuJoCo's library into the wheel) on the PATH.
PATH="$venv/bin:$PATH" "$venv/bin/maturin" build --release --locked --quiet --auditwheel repair -o target/wheels
"${pip[@]}" --force-reinstall --no-deps target/wheels/snn4hrl-*.whl
echo "python-package: snn4hrl $("$py" -c 'import snn4hrl; print(snn4hrl.__version__)') installed in $venv"
if [ "${2:-}" = --test ]; then
    SNN4HRL_BIN="$PWD/target/release/snn4hrl" "$py" -m pytest -q -p no:cacheprovider python/tests
fi
