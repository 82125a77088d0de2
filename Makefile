# snn4hrl — the two commands of the README:
#   make demo   set everything up, build, and pre-train skills on the MuJoCo Swimmer
#   make test   set everything up and run the whole test suite
# Other targets: setup, build, check (rustfmt and clippy), install (snn4hrl on the PATH), python (the Python
# package into .venv), bench, experiments-smoke (every `snn4hrl experiment` at scale 1e-6), clean.

SHELL := /bin/bash
# Where MuJoCo goes: /usr/local as root (pkg-config finds it unaided), ./.mujoco otherwise.
MUJOCO_PREFIX ?= $(if $(filter 0,$(shell id -u)),/usr/local,$(CURDIR)/.mujoco)
ifneq ($(MUJOCO_PREFIX),/usr/local)
export PKG_CONFIG_PATH := $(MUJOCO_PREFIX)/lib/pkgconfig:$(PKG_CONFIG_PATH)
# The binary looks for libmujoco beside itself first (PREFIX/lib after `make install`), then here.
export RUSTFLAGS := -C link-arg=-Wl,-rpath,$$ORIGIN/../lib -C link-arg=-Wl,-rpath,$(MUJOCO_PREFIX)/lib $(RUSTFLAGS)
endif
# Where `make install` puts the binary (PREFIX/bin) and, without root, MuJoCo's library (PREFIX/lib).
PREFIX ?= $(if $(filter 0,$(shell id -u)),/usr/local,$(HOME)/.local)

BIN := target/release/snn4hrl
# The demo: paper settings (batch 50k, path 500, K 6, 2×32, bilinear, α_H 0.01, mesh 10) for
# DEMO_ITERATIONS TRPO iterations on all cores.
DEMO_ITERATIONS ?= 100
DEMO_OUT ?= runs/demo

# The virtual environment `make python` installs the Python package into (and the tests use).
VENV ?= .venv

.PHONY: setup build install check demo test python bench experiments-smoke clean

setup:
	scripts/setup.sh $(MUJOCO_PREFIX)

build: setup
	cargo build --release --locked

# The house checks CI runs before the tests: rustfmt (rustfmt.toml) and clippy, warnings as errors.
check: setup
	cargo fmt --all --check
	cargo clippy --workspace --all-targets --locked -- -D warnings

# snn4hrl on the PATH: as root /usr/local/bin (MuJoCo is already in /usr/local/lib); otherwise
# ~/.local/bin, with MuJoCo's library copied to ~/.local/lib where the binary finds it.
install: build
	install -D -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/snn4hrl
	@if [ "$(MUJOCO_PREFIX)" != /usr/local ]; then \
		install -D -m 755 $(MUJOCO_PREFIX)/lib/libmujoco.so.3.17.0 $(DESTDIR)$(PREFIX)/lib/libmujoco.so.3.17.0; \
	fi
	@echo "installed $(PREFIX)/bin/snn4hrl"
	@case ":$$PATH:" in *":$(PREFIX)/bin:"*) ;; *) echo "note: $(PREFIX)/bin is not on your PATH; add it, e.g. export PATH=\"$(PREFIX)/bin:\$$PATH\"";; esac

demo: build
	$(BIN) pretrain --preset swimmer-snn-bilinear-mi --set n_iterations=$(DEMO_ITERATIONS) --out $(DEMO_OUT) --force

# The Rust tests (the Python extension, a module for the interpreter to load, has none of its
# own), then the Python package's, against the release binary.
test: setup build
	@if cargo nextest --version >/dev/null 2>&1; then \
		cargo nextest run --workspace --exclude snn4hrl-py --locked --no-fail-fast; \
	else \
		cargo test --workspace --exclude snn4hrl-py --locked --lib --bins --tests; \
	fi
	cargo test --workspace --exclude snn4hrl-py --locked --doc
	scripts/python-package.sh $(VENV) --test

# The Python package `snn4hrl` (Gymnasium environments) built and installed into $(VENV).
python: build
	scripts/python-package.sh $(VENV)

bench: build
	$(BIN) bench

# Every experiment of the paper end to end at a tiny scale, into runs/experiments-smoke.
experiments-smoke: build
	set -e; for e in $$($(BIN) experiment --list | awk 'NR > 1 && NF > 3 && $$1 != "run" && $$1 != "total" && $$1 != "expected:" {print $$1}'); do \
		$(BIN) experiment $$e --scale 0.000001 --out runs/experiments-smoke; \
	done

clean:
	cargo clean
