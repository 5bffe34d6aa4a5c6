# treedyn: everything a fresh machine needs, from the machine's Rust and Python alone.
#   make demo   set up, build, run the main job on the bundled 7-DoF arm
#   make test   set up, build, run cargo test and pytest, build the docs site (strict)
#   make docs   set up, build, the documentation site into site/
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.deps-stamp
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)
# (MkDocs Material's banner about its successor, printed on every build)
export NO_MKDOCS_2_WARNING := 1

.PHONY: demo demo-quadruped test build venv cargo-test pytest docs docs-strict bench clean memcheck

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "maturin>=1.5,<2" "numpy>=1.22" "matplotlib>=3.5" "pytest>=7" "pin>=3,<5" "example-robot-data>=4" "selenium>=4.10" "pybullet>=3.2"
	# the MuJoCo oracle of tests/test_mjcf.py (mujoco-core: the engine, numpy only) and the MJCF
	# files it reads (gymnasium's and dm_control's XML only: their dependencies are not needed);
	# exact versions, as the test lists every file of these packages
	$(PY) -m pip install --quiet "mujoco-core==4.1.0"
	$(PY) -m pip install --quiet --no-deps "mujoco==4.1.0" "gymnasium==1.4.0" "dm_control==1.0.53"
	# Ray, for treedyn.distributed and tests/test_distributed.py (a local two-node cluster)
	$(PY) -m pip install --quiet "ray==2.60.0"
	# the control extra (scipy: dlqr), the progress bars (tqdm) and the documentation site (make docs:
	# MkDocs Material + mkdocstrings, black to lay out the signatures; no plugin fetches anything at build time)
	$(PY) -m pip install --quiet "scipy==1.17.1" "tqdm==4.70.1"
	# tests/test_identification.py: BLAS held to one thread around its many small fits (threadpoolctl)
	$(PY) -m pip install --quiet "threadpoolctl==3.8.0"
	$(PY) -m pip install --quiet "mkdocs==1.6.1" "mkdocs-material==9.8.1" "mkdocstrings==1.0.8" "mkdocstrings-python==2.0.11" "griffelib==2.4.1" "black==26.10.1"
	# the HTML replay's mesh reading (treedyn[viewer]): trimesh, pycollada for DAE, fast-simplification
	$(PY) -m pip install --quiet "trimesh==5.2.0" "pycollada==0.9.3" "fast-simplification==0.2.0"
	touch $@

venv: $(STAMP)

# the extension in release mode, installed into .venv (editable: python/ is used in place)
build: $(STAMP)
	$(VENV)/bin/maturin develop --release --quiet

# 5 s of the bundled arm falling under gravity onto its joint limits (semi-implicit Euler time
# stepping at 1 kHz, which the limits need), with the rotor inertia (armature) of typical
# actuators, 0.1 kg m^2 per joint
demo: build
	$(VENV)/bin/treedyn info arm7
	@echo
	@mkdir -p demo
	$(VENV)/bin/treedyn simulate arm7 --duration 5 --dt 1e-3 --joint-limits --armature 0.1 \
		--q0 0,0.5,0,0,0,0,0 --out demo/run.npz --plot demo/run.png --html demo/run.html

# ANYmal (example-robot-data) dropped 10 cm onto the ground, standing under PD (examples/quadruped_stand.py)
demo-quadruped: build
	@mkdir -p demo
	$(PY) examples/quadruped_stand.py --duration 3 --out demo/quadruped.npz --plot demo/quadruped.png \
		--html demo/quadruped.html

cargo-test:
	cargo test --quiet

pytest: build
	$(PY) -m pytest -q

# the documentation site (mkdocs.yml, docs/) -> site/; make test builds it in strict mode, where a
# warning (a broken link or reference, a docstring griffe cannot read) fails
docs: build
	$(VENV)/bin/mkdocs build --quiet

docs-strict: build
	$(VENV)/bin/mkdocs build --strict --quiet

test: cargo-test pytest docs-strict

# the malformed-URDF suite (crates/treedyn/tests/malformed) under valgrind: a leak, an invalid
# read or write, or a wrong message fails the target
memcheck:
	cargo build --quiet --example malformed_suite
	valgrind --quiet --leak-check=full --error-exitcode=1 target/debug/examples/malformed_suite crates/treedyn/tests/malformed

# benchmarks (not part of make test): simulation throughput, then treedyn vs Pinocchio (Rust vs C++,
# Python vs Python) on 7 example-robot-data models -> bench/results.md (~7 min on 2 cores from scratch),
# then td.rollout vs mujoco.rollout on three MJCF models -> bench/rollout.md (~2 min), then contact
# simulation (td.simulate with a ground vs mj_step on gymnasium's ant) -> bench/contact.md (~10 s)
ROBOTS = $(shell $(PY) -c "import sysconfig; print(sysconfig.get_paths()['purelib'])" 2>/dev/null)/cmeel.prefix/share/example-robot-data/robots
BENCH_STAMP := $(VENV)/.bench-deps-stamp
$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install --quiet cmeel-eigen cmeel-urdfdom-headers
	touch $@

bench: build $(BENCH_STAMP)
	cargo run --release --quiet -p treedyn-benches --bin simulate -- \
		$(ROBOTS)/panda_description/urdf/panda.urdf $(ROBOTS)/talos_data/robots/talos_full_v2.urdf:floating
	$(PY) benches/report.py
	$(PY) benches/rollout.py
	$(PY) benches/contact.py --out bench/contact.md

clean:
	rm -rf $(VENV) target bench/states bench/build bench/json site
