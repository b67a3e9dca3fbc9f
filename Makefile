# The two fresh-machine commands of the README, and CI's steps.
# `make demo` and `make test` share one dev build (dependencies optimised), so the
# CLI, the tests and the demo never compile the workspace twice.

SCENE ?= scenes/thesis/4.7-four-robot-square-lab.toml

# Every build of CI has the renderer and the window backend, so lint, tests and the demo
# share one; `lint` also checks the headless build that compiles no renderer.
FEATURES = --features omni-scenes/window

.PHONY: setup python-env demo test check lint lint-rest fuzz soak lab-demo lockstep-demo stress ci bench calibration-check coverage-scan slurm-check break-check

# System packages: OpenCV's core, imgproc and calib3d (the tracker), clang (the opencv
# crate generates its bindings with libclang), Mesa's Vulkan drivers (rendering without a
# GPU), the X11 client libraries winit loads for `--render window`, and Xvfb (the window
# test's X server), FFmpeg (`video.mp4`). Installed with apt when missing; the plots use
# a bundled font.
SYSTEM_PACKAGES = libopencv-core-dev libopencv-imgproc-dev libopencv-calib3d-dev libopencv-videoio-dev libopencv-imgcodecs-dev clang libclang-dev \
	ffmpeg mesa-vulkan-drivers libvulkan1 libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon-x11-0 xvfb

setup:
	@command -v cargo >/dev/null || { echo "cargo not found: install Rust (rustup) first"; exit 1; }
	@dpkg -s $(SYSTEM_PACKAGES) >/dev/null 2>&1 || { \
	  echo "installing $(SYSTEM_PACKAGES)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(SYSTEM_PACKAGES) >/dev/null; }

# The demo runs the omnitwin binary of the test build: `cargo run -p omni-scenes` would
# resolve features without the other members and rebuild bevy's renderer a second time.
CARGO_TARGET_DIR ?= target

demo: setup
	cargo test --workspace $(FEATURES) --no-run
	$(CARGO_TARGET_DIR)/debug/omnitwin run $(SCENE) --render offscreen

# Four test threads on two cores: the end-to-end binaries' lab, lockstep and window tests
# wait on robot processes and the wall clock (scenes/tests/it used 61 % of two cores on
# two threads), so the CPU-bound tests run meanwhile; measured in docs/testing.md.
# pytest runs beside them on the programs of the same build (its log shown after), and
# the target fails if either fails.
test: setup python-env
	cargo test --workspace $(FEATURES) --no-run
	@OMNITWIN_BIN=$(abspath $(CARGO_TARGET_DIR))/debug $(PYTHON_VENV)/bin/pytest -q python/omnitwin/tests \
	  > $(CARGO_TARGET_DIR)/pytest.log 2>&1 & py=$$!; \
	cargo test --workspace $(FEATURES) -- --test-threads 4; rust=$$?; \
	wait $$py; python=$$?; echo "pytest -q python/omnitwin/tests:"; cat $(CARGO_TARGET_DIR)/pytest.log; \
	test $$rust = 0 && test $$python = 0

# The fast tier, the loop to use while working: every crate below the bevy runner, each
# one's unit and integration tests (the controllers, the protocol, the logs, the robot's
# parts and configuration, the camera model, the twin's physics and frame renderer, the
# tracker, the scene format); left to `make test`: bevy (the runner and everything above
# it), the robot's processes on the wall clock (robot_process, fail_safe) and the tracker's
# budgets on rendered frames (omni-vision-check). Timed in docs/testing.md.
# `make test` stays the whole suite.
FAST_CRATES = -p omni-controllers -p omni-protocol -p omni-logs -p omni-camera -p omni-twin-model \
	-p omni-twin -p omni-vision -p omni-scene
check: setup
	cargo test $(FAST_CRATES) -p omni-robot -- --skip robot_process:: --skip fail_safe::

# The Python package as a user installs it (`pip install ./python/omnitwin`), with pytest,
# in a virtual environment of its own; reinstalled whenever its sources change, so its
# tests run this code.
PYTHON_VENV = $(CARGO_TARGET_DIR)/python-venv
PYTHON_SOURCES = $(wildcard python/omnitwin/src/omnitwin/*.py) python/omnitwin/pyproject.toml
python-env: $(PYTHON_VENV)/installed.stamp
$(PYTHON_VENV)/installed.stamp: $(PYTHON_SOURCES)
	@test -x $(PYTHON_VENV)/bin/pytest || { python3 -m venv $(PYTHON_VENV) && $(PYTHON_VENV)/bin/pip install -q pytest setuptools wheel; } \
	  || { echo "python3 -m venv failed: install Python 3 with its venv module (Debian: python3-venv)"; exit 1; }
	$(PYTHON_VENV)/bin/pip install -q --no-deps --no-build-isolation --force-reinstall ./python/omnitwin
	@touch $@

lint: setup
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets $(FEATURES) -- -D warnings
	cargo check -p omni-scenes --all-targets

# CI lints inside the test build instead: .ci/run exports RUSTC_WORKSPACE_WRAPPER=clippy-driver
# and RUSTFLAGS="-D warnings", so clippy's driver compiles the workspace while `make test`
# builds it and the dependencies are compiled once, not once for clippy and once for the
# tests. `lint-rest` then lints what the tests do not build (benches, examples) and checks
# the headless build.
lint-rest: setup
	cargo test --workspace $(FEATURES) --benches --examples --no-run
	cargo check -p omni-scenes --all-targets

# 10^6 mutated inputs per loader (scene, camera calibration, calibrated parameters,
# tracker settings, both log readers) and of the lab protocol's packets, on the test
# build (timed in docs/testing.md's CI table).
fuzz: setup
	OMNI_FUZZ_EXECS=1000000 cargo test --workspace $(FEATURES) --test fuzz -- --nocapture

# 24 simulated hours of the 4.7 lab experiment at full fidelity, restarted every 3 minutes
# with a new seed, two runs at a time in one process of the test build (the per-pixel
# crates are optimised there as in release); each run's logs are checked and the memory
# noted (runs/soak/soak.csv, soak.json); timed in docs/testing.md's CI table.
soak: setup
	cargo test --workspace $(FEATURES) --no-run
	$(CARGO_TARGET_DIR)/debug/omnitwin soak scenes/thesis/4.7-four-robot-square-lab.toml \
	  --hours 24 --restart-every 180 --jobs 2 --out runs/soak

# The lab on loopback (docs/lab.md): four omnitwin-robot processes run 4.7 against
# `omnitwin world` on the wall clock (30 s), their own logs compared; runs/lab-demo.
lab-demo: setup
	cargo test --workspace $(FEATURES) --no-run
	scripts/lab-demo

# 4.7 at dynamic fidelity in lockstep with four `omnitwin-robot` and four Python robots,
# each twice: how fast, and whether the two runs are alike; runs/lockstep-demo.
lockstep-demo: setup python-env
	cargo test --workspace $(FEATURES) --no-run
	PYTHON=$(PYTHON_VENV)/bin/python scripts/lockstep-demo

# The scaling table of the README (runs/stress/stress.md), on the release build.
stress: setup
	cargo build --release -p omni-scenes
	$(CARGO_TARGET_DIR)/release/omnitwin stress --out runs/stress

ci: lint test fuzz demo soak lab-demo lockstep-demo

bench: setup
	cargo bench --bench agent_tick --bench scene_run
	cargo bench -p omni-protocol --bench packet_codec
	cargo bench --bench dynamic_scale
	cargo bench --bench vision_pipeline
	cargo bench --bench full_loop
	cargo bench --workspace $(FEATURES) --bench offscreen_render

# Refits the shipped parameter file from the Robotino logs (the gray runs whose direction is
# a multiple of 30 degrees, and the identification log) and checks that
# docs/calibration/robotino-gray-surface.json is what the code gives today. The logs come
# from ROBOTINO when it is given, else from the archive vendored in tests/data/robotino
# (3 MB, unpacked into runs/<target>-logs). On the test build, about 4 min after it.
ROBOTINO ?=
ROBOTINO_ARCHIVE = tests/data/robotino/gray-surface.tar.xz
# Sets the shell's `dir` to the logs' folder: ROBOTINO, else the archive unpacked afresh
# into a folder of the target's own, so that two targets can run at once.
ROBOTINO_DIR = dir="$(ROBOTINO)"; if [ -z "$$dir" ]; then dir=runs/$@-logs; rm -rf "$$dir"; \
	mkdir -p "$$dir"; tar xJf $(ROBOTINO_ARCHIVE) -C "$$dir"; fi
calibration-check: setup
	cargo test --workspace $(FEATURES) --no-run
	@mkdir -p runs
	@$(ROBOTINO_DIR); \
	train=$$(scripts/gray-split "$$dir"); \
	echo "calibrating on $$(echo $$train | wc -w) gray runs of $$dir"; \
	$(CARGO_TARGET_DIR)/debug/omnitwin calibrate --profile robotino --out runs/calibration.json \
	  "$$dir"/dc_motor_identification/data_for_identification_with_integral.csv $$train
	cmp runs/calibration.json docs/calibration/robotino-gray-surface.json
	@echo "docs/calibration/robotino-gray-surface.json is what calibrate gives today"

# The stochastic twin's coverage against the size of its spread (the shipped spreads times
# 0.6 to 1.1), on the gray split's training and held-out runs: runs/coverage-scan/. Logs as
# for calibration-check (its time is in docs/lab-logs.md).
coverage-scan: setup
	cargo test --workspace $(FEATURES) --no-run
	@$(ROBOTINO_DIR); \
	OMNITWIN=$(CARGO_TARGET_DIR)/debug/omnitwin scripts/coverage-scan "$$dir" \
	  docs/calibration/robotino-gray-surface.json runs/coverage-scan

# A real single-node Slurm (Debian's slurm-wlm and munge, installed when missing), started
# in a private folder, runs sweeps as 4-shard array jobs with a cancelled task, a task
# killed with SIGKILL and two sweeps at once; every daemon it started is stopped again.
slurm-check: setup
	cargo test --workspace $(FEATURES) --no-run
	OMNITWIN=$(CARGO_TARGET_DIR)/debug/omnitwin scripts/slurm-check

# The code broken on purpose, one edit at a time (tests/breaks/*.txt), each break's failing
# tests listed; exits 1 if a break passes every test. About 4 minutes on a warm test build.
break-check: setup
	@status=0; for list in tests/breaks/*.txt; do echo "== $$list"; scripts/break-check $$list || status=1; done; exit $$status
