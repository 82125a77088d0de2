#!/usr/bin/env bash
# Builds the Python package `snn4hrl` (a wheel that carries MuJoCo's library, so nothing needs
# LD_LIBRARY_PATH) and installs it into the virtual environment VENV, made if missing; with
# --test, runs the package's tests there against the release binary (target/release/snn4hrl).
#
# Usage: scripts/python-package.sh VENV [--test]     (the Makefile's `python` and `test`)
# The build and test tools are pinned here; the package itself needs numpy and gymnasium, its
# tests pytest and Stable-Baselines3.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${1:?usage: scripts/python-package.sh VENV [--test]}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
venv=$(realpath "$venv")
py="$venv/bin/python"
"$py" -m pip install -q --disable-pip-version-check maturin==1.16.0 patchelf==0.19.3.0 gymnasium==1.4.0 numpy==2.4.6
if [ "${2:-}" = --test ]; then
    # The tests also train a manager with Stable-Baselines3 (PyTorch from PyPI: a few GB) and
    # read the runs' event files back with TensorBoard's own reader.
    "$py" -m pip install -q --disable-pip-version-check pytest==9.2.0 stable-baselines3==2.9.2 torch==2.15.0 \
        tensorboard==2.22.0
fi
# maturin patches its copy of the module in target/maturin; a stale copy fails the next repair.
rm -rf target/maturin target/wheels/snn4hrl-*.whl
# maturin finds patchelf (which puts MuJoCo's library into the wheel) on the PATH.
PATH="$venv/bin:$PATH" "$venv/bin/maturin" build --release --locked --quiet --auditwheel repair -o target/wheels
"$py" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps target/wheels/snn4hrl-*.whl
echo "python-package: snn4hrl $("$py" -c 'import snn4hrl; print(snn4hrl.__version__)') installed in $venv"
if [ "${2:-}" = --test ]; then
    SNN4HRL_BIN="$PWD/target/release/snn4hrl" "$py" -m pytest -q -p no:cacheprovider python/tests
fi
