# The two fresh-machine commands of the README, and CI's steps.
# `make demo` and `make test` share one dev build (dependencies optimised), so the
# CLI, the tests and the demo never compile the workspace twice.

SCENE ?= scenes/thesis/6-search-and-rescue.toml

.PHONY: setup demo test lint ci bench

# System packages: OpenCV's core, imgproc and calib3d (the tracker) and clang (the opencv
# crate generates its bindings with libclang). Installed with apt when missing; the plots
# use a bundled font.
SYSTEM_PACKAGES = libopencv-core-dev libopencv-imgproc-dev libopencv-calib3d-dev clang libclang-dev

setup:
	@command -v cargo >/dev/null || { echo "cargo not found: install Rust (rustup) first"; exit 1; }
	@dpkg -s $(SYSTEM_PACKAGES) >/dev/null 2>&1 || { \
	  echo "installing $(SYSTEM_PACKAGES)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(SYSTEM_PACKAGES) >/dev/null; }

demo: setup
	cargo run -p omni-scenes --bin omnitwin -- run $(SCENE)

test: setup
	cargo test --workspace

lint: setup
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings

ci: lint test demo

bench: setup
	cargo bench --bench agent_tick --bench scene_run
	cargo bench --bench dynamic_scale
	cargo bench --bench vision_pipeline
	cargo bench --bench full_loop
