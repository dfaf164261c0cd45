# skyaxis — `make help` lists every target.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python

.DEFAULT_GOAL := help
.PHONY: help venv test lint lane-py lane-board test-py test-par test-serial test-soak test-mpy test-rp2 sim bench soak mpy flash repl wheel clean

PORT ?= auto

help:  ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z0-9_-]+:.*## / {printf "  make %-10s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(BIN)/.installed: requirements-dev.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -r requirements-dev.txt
	touch $@

node_modules/.installed: package.json package-lock.json
	npm ci --no-audit --no-fund
	touch $@

venv: $(BIN)/.installed node_modules/.installed  ## create .venv and node_modules (done by every target that needs them)

test: $(BIN)/.installed node_modules/.installed  ## the linter, then every test lane at once: CPython (pytest) then the soak; the emulated RP2040 then the other real-time tests (pty, HTTP, browser); MicroPython (WebAssembly port)
	@$(MAKE) --no-print-directory lint
	@$(MAKE) --no-print-directory -j3 lane-py lane-board test-mpy

lint: $(BIN)/.installed  ## ruff over host/, sim/, tests/, bench/ and firmware/ (rules in pyproject.toml): zero findings
	$(BIN)/ruff check --no-cache host sim tests bench firmware

lane-py: test-par
	@$(MAKE) --no-print-directory test-soak

lane-board: test-rp2
	@$(MAKE) --no-print-directory test-serial

test-py: $(BIN)/.installed  ## CPython lane: firmware, simulator and host tests with pytest (one worker per CPU, then the real-time ones and the soak in one process each)
	@$(MAKE) --no-print-directory test-par
	@$(MAKE) --no-print-directory test-serial
	@$(MAKE) --no-print-directory test-soak

test-par: $(BIN)/.installed
	$(PY) -m pytest tests -n auto --dist worksteal -m "not serial and not rp2" --durations=25

test-serial: $(BIN)/.installed
	$(PY) -m pytest tests -m "serial and not soak" --durations=5

test-soak: $(BIN)/.installed
	$(PY) -m pytest tests -m soak --durations=1

test-mpy: node_modules/.installed  ## MicroPython lane: the firmware's own tests under MicroPython 1.27
	node tests/mpy/run.mjs

test-rp2: $(BIN)/.installed node_modules/.installed  ## emulated-RP2040 lane: the firmware flashed onto MicroPython's real rp2 port in rp2040js, driven through its pins (~1.5 min)
	$(PY) -m pytest tests/rp2 -m rp2 -p no:xdist --durations=5

sim: $(BIN)/.installed node_modules/.installed  ## run the simulated board in real time with the bridge and its web console (Ctrl-C stops)
	$(PY) -m sim

soak: $(BIN)/.installed node_modules/.installed  ## 12 simulated hours of load on the bridge and board, and a MicroPython heap soak (figures)
	$(PY) bench/soak.py
	node bench/soak_mpy.mjs 60

bench: $(BIN)/.installed  ## print benchmark figures (tick cost, simulator speed, Modbus round trips, rate search, plate-solve time, web console load, FAST-scale actuator plant, Alpaca beside a peer server, the whole stack in virtual time)
	$(PY) bench/tick_cost.py
	$(PY) bench/modbus_rtt.py
	$(PY) bench/rates_search.py
	$(PY) bench/solve_time.py
	$(PY) bench/console_load.py
	$(PY) bench/fast_scale.py
	$(PY) bench/alpaca_peer.py
	$(PY) bench/whole_stack.py

mpy: $(BIN)/.installed  ## compile every firmware file with mpy-cross into build/mpy
	@mkdir -p build/mpy
	@cd firmware && find . -name '*.py' | while read f; do \
	  mkdir -p ../build/mpy/$$(dirname $$f); \
	  ../$(BIN)/mpy-cross -o ../build/mpy/$${f%.py}.mpy $$f || exit 1; done
	@echo "compiled firmware into build/mpy"

flash: $(BIN)/.installed  ## compile the firmware (mpy-cross) and copy it to the board: make flash PORT=/dev/ttyACM0
	$(PY) -m host.tools.flash --port $(PORT)

repl: $(BIN)/.installed  ## the board's MicroPython REPL (Ctrl-] leaves): make repl PORT=/dev/ttyACM0
	$(BIN)/mpremote connect $(PORT) repl

wheel: $(BIN)/.installed node_modules/.installed  ## build the installable package (dist/skyaxis-*.whl: skyaxis-sim, -bridge, -tools, -flash; docs/install.md)
	rm -rf host/console/vendor && mkdir -p host/console/vendor/three/build host/console/vendor/three/addons/controls
	cp node_modules/three/build/three.module.js node_modules/three/build/three.core.js host/console/vendor/three/build/
	cp node_modules/three/examples/jsm/controls/OrbitControls.js host/console/vendor/three/addons/controls/
	cp node_modules/three/LICENSE host/console/vendor/three/
	rm -rf build/lib dist
	$(BIN)/pip wheel --no-deps -w dist . -q
	rm -rf host/console/vendor build/lib build/bdist.*
	@ls dist/*.whl

clean:  ## remove .venv, node_modules and build output
	rm -rf $(VENV) node_modules build .pytest_cache
