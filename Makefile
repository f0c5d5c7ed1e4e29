# drilltwin — the two commands of the README:
#   make demo   installs into .venv and runs the main job (the real-time digital-twin demo)
#   make test   installs into .venv (and the Debian packages the tests need) and runs the test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo simulate test bench stability-map clean

$(BIN)/drilltwin: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $@

demo: $(BIN)/drilltwin
	$(BIN)/drilltwin demo --duration 120 --out out/demo

simulate: $(BIN)/drilltwin
	$(BIN)/drilltwin simulate examples/thesis_8.5in.yaml --wob "150 kN" --speed "10 rad/s" --perturbation 0.05 --out out/simulate-stick-slip
	$(BIN)/drilltwin simulate examples/thesis_8.5in.yaml --perturbation 0.05 --out out/simulate-stable

test: $(BIN)/drilltwin
	bash scripts/system-packages.sh
	DRILLTWIN_REQUIRE_POSTGRES=1 DRILLTWIN_REQUIRE_BROWSER=1 $(BIN)/pytest -q

stability-map: $(BIN)/drilltwin
	$(BIN)/drilltwin stability-map examples/thesis_8.5in.yaml --n-wob 40 --n-speed 40 --out out/stability_map

bench: $(BIN)/drilltwin
	$(BIN)/pip install --quiet -e ".[test,bench]"
	$(BIN)/python benchmarks/bench_rgd.py
	$(BIN)/python benchmarks/bench_map.py
	$(BIN)/python benchmarks/bench_wits0.py
	$(BIN)/python benchmarks/bench_logs.py
	$(BIN)/python benchmarks/bench_store.py
	$(BIN)/python benchmarks/bench_hil_loop.py
	$(BIN)/python benchmarks/bench_kick.py
	$(BIN)/python benchmarks/bench_twin.py
	$(BIN)/python benchmarks/bench_nmpc.py
	$(BIN)/python benchmarks/autodriller.py
	$(BIN)/python benchmarks/bench_plan.py
	$(BIN)/python benchmarks/bench_rop.py
	$(BIN)/python benchmarks/bench_demo.py
	$(BIN)/python benchmarks/bench_stick_slip.py

clean:
	rm -rf $(VENV) out .pytest_cache
