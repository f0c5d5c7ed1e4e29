# drilltwin — the two commands of the README:
#   make demo   installs into .venv and runs the main job (the real-time digital-twin demo)
#   make test   installs into .venv (and the Debian packages the tests need) and runs the test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo simulate test bench bench-save stability-map clean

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

BENCH_SAVE ?= 0
BENCHMARKS := bench_rgd bench_map bench_wits0 bench_logs bench_store bench_hil_loop bench_kick bench_twin bench_nmpc autodriller bench_plan bench_rop bench_demo bench_stick_slip

# make bench: every benchmark, results to out/bench/ (the committed benchmarks/results/ untouched);
# make bench-save: the same, written to benchmarks/results/ (what the README quotes).
bench: $(BIN)/drilltwin
	$(BIN)/pip install --quiet -e ".[test,bench]"
	set -e; for b in $(BENCHMARKS); do BENCH_SAVE=$(BENCH_SAVE) $(BIN)/python benchmarks/$$b.py; done

bench-save:
	$(MAKE) bench BENCH_SAVE=1

clean:
	rm -rf $(VENV) out .pytest_cache
