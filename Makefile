# The two commands: `make demo` runs the main job, `make test` passes the tests.
# Both need only python3 on the machine: they make .venv and install the package into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: install demo test lcmtypes bench bench-contact bench-surfaces figures clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job: the paper task under the neural hybrid controller, and its figures.
demo: $(STAMP)
	$(BIN)/scorbot-drake simulate --scenario paper --controller neural --out out/demo
	$(BIN)/scorbot-drake plot out/demo --joint 2

# The README's numbers and figures: paper and tuned presets, the PD baseline, the task, the comparisons
# (the paper's three controllers, then all six compensators).
figures: $(STAMP)
	$(BIN)/scorbot-drake simulate --scenario paper --controller neural --out out/paper --quiet
	$(BIN)/scorbot-drake simulate --scenario tuned --controller neural --out out/tuned --quiet
	$(BIN)/scorbot-drake simulate --scenario paper --controller pd --out out/pd --quiet
	$(BIN)/scorbot-drake plot out/paper --joint 2
	$(BIN)/scorbot-drake plot out/tuned --joint 2
	$(BIN)/scorbot-drake reference --scenario paper --plot docs/figures/fig3_reference.png
	cp out/paper/fig4_joint2.png docs/figures/paper_fig4_joint2.png
	cp out/paper/fig5_force.png docs/figures/paper_fig5_force.png
	cp out/paper/fig6_learning_joint2.png docs/figures/paper_fig6_learning_joint2.png
	cp out/tuned/fig4_joint2.png docs/figures/tuned_fig4_joint2.png
	cp out/tuned/fig5_force.png docs/figures/tuned_fig5_force.png
	$(BIN)/scorbot-drake compare --scenario paper --seeds 5 --out out/compare_paper --quiet
	$(BIN)/scorbot-drake compare --scenario tuned --seeds 5 --out out/compare_tuned --quiet
	cp out/compare_paper/compare.png docs/figures/compare_paper.png
	cp out/compare_tuned/compare.png docs/figures/compare_tuned.png
	$(BIN)/scorbot-drake compare --scenario paper --controllers neural rbf two_layer neural_force adaptive pd --seeds 5 --out out/compare6_paper --quiet
	$(BIN)/scorbot-drake compare --scenario tuned --controllers neural rbf two_layer neural_force adaptive pd --seeds 5 --out out/compare6_tuned --quiet
	cp out/compare6_paper/compare.png docs/figures/compare6_paper.png
	cp out/compare6_tuned/compare.png docs/figures/compare6_tuned.png

test: $(STAMP)
	$(BIN)/python -m pytest -q

# The link's own LCM types' Python, from their definition (tests/test_handshake.py checks that
# what is committed is what lcm-gen makes of it).
lcmtypes: $(STAMP)
	$(BIN)/lcm-gen -p --ppath scorbot_drake/wire/lcmtypes scorbot_drake/wire/lcmtypes/scorbot_link.lcm

# The ratios to the floor and their targets (floor, a minimal Python controller alone and in the
# project's loop, neural, adaptive, side by side in 0.25 s chunks over the whole task, median of
# 3), the speed benchmark (floor, station, neural (full and decimated log), adaptive, the CLI from
# process start to exit, each in its own process: memory, log size, the CLI's real-time factor),
# then the ablation of the neural and the adaptive loop (each piece taken out in turn) and the
# neural loop built up from the floor piece by piece (both side by side in chunks too), all into
# benchmarks/results.json; about 12 minutes.
bench: $(STAMP)
	$(BIN)/python benchmarks/interleaved.py --repeats 3 --out benchmarks/results.json
	$(BIN)/python benchmarks/speed.py --repeats 3
	$(BIN)/python benchmarks/ablation.py --repeats 3 --out benchmarks/results.json
	$(BIN)/python benchmarks/ablation.py --repeats 3 --controller adaptive --cases floor full no_logger no_diagnostics no_sensor no_friction no_reference core --out benchmarks/results.json
	$(BIN)/python benchmarks/build_up.py --repeats 5 --out benchmarks/results.json

# The contact alternatives of the world (SPEC section 2) on the contact rig, on the table and on
# the curved surfaces (about 8 minutes); then the surface scenarios run whole (about 5 minutes).
bench-contact: $(STAMP)
	$(BIN)/python benchmarks/contact_study.py
	$(BIN)/python benchmarks/contact_surfaces.py

bench-surfaces: $(STAMP)
	$(BIN)/python benchmarks/surface_tasks.py

clean:
	rm -rf $(VENV) build *.egg-info scorbot_drake.egg-info
