# The two fresh-machine commands of the README, and CI's steps.
# `make demo` and `make test` share one dev build (dependencies optimised), so the
# CLI, the tests and the demo never compile the workspace twice.

SCENE ?= scenes/thesis/6-search-and-rescue.toml

.PHONY: setup demo test lint ci bench

# System packages. Nothing beyond the Rust toolchain is needed yet: the plots use a
# bundled font. Later issues add OpenCV, clang and Mesa's software Vulkan here.
setup:
	@command -v cargo >/dev/null || { echo "cargo not found: install Rust (rustup) first"; exit 1; }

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
