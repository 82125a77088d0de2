# snn4hrl — the two commands of the README:
#   make demo   set everything up, build, and pre-train skills on the MuJoCo Swimmer
#   make test   set everything up and run the whole test suite
# Other targets: setup, build, bench, experiments-smoke (every `snn4hrl experiment` at scale 1e-6), clean.

SHELL := /bin/bash
# Where MuJoCo goes: /usr/local as root (pkg-config finds it unaided), ./.mujoco otherwise.
MUJOCO_PREFIX ?= $(if $(filter 0,$(shell id -u)),/usr/local,$(CURDIR)/.mujoco)
ifneq ($(MUJOCO_PREFIX),/usr/local)
export PKG_CONFIG_PATH := $(MUJOCO_PREFIX)/lib/pkgconfig:$(PKG_CONFIG_PATH)
export RUSTFLAGS := -C link-arg=-Wl,-rpath,$(MUJOCO_PREFIX)/lib $(RUSTFLAGS)
endif

BIN := target/release/snn4hrl
# The demo: paper settings (batch 50k, path 500, K 6, 2×32, bilinear, α_H 0.01, mesh 10) for
# DEMO_ITERATIONS TRPO iterations on all cores.
DEMO_ITERATIONS ?= 100
DEMO_OUT ?= runs/demo

.PHONY: setup build demo test bench experiments-smoke clean

setup:
	scripts/setup.sh $(MUJOCO_PREFIX)

build: setup
	cargo build --release --locked

demo: build
	$(BIN) pretrain --preset swimmer-snn-bilinear-mi --set n_iterations=$(DEMO_ITERATIONS) --out $(DEMO_OUT) --force

test: setup
	@if cargo nextest --version >/dev/null 2>&1; then \
		cargo nextest run --workspace --locked --no-fail-fast; \
	else \
		cargo test --workspace --locked --lib --bins --tests; \
	fi
	cargo test --workspace --locked --doc

bench: build
	$(BIN) bench

# Every experiment of the paper end to end at a tiny scale, into runs/experiments-smoke.
experiments-smoke: build
	set -e; for e in $$($(BIN) experiment --list | awk 'NR > 1 && NF > 3 && $$1 != "run" {print $$1}'); do \
		$(BIN) experiment $$e --scale 0.000001 --out runs/experiments-smoke; \
	done

clean:
	cargo clean
