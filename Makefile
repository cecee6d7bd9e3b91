# Thin wrapper: installs missing Debian packages, then configures, builds
# and runs with CMake. `make demo` is the main job, `make check` the tests.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_OUT ?= demo-out
CHECK_FUZZ_SECONDS ?= 8
# -Werror is for the project's own checks (make check, CI), never a default.
WERROR ?= OFF
# No "Entering/Leaving directory" lines from the makes below this one (the
# ones CMake's Makefiles run for `cmake --build` included): they inherit it.
MAKEFLAGS += --no-print-directory

.PHONY: all deps build demo check release-check test-asan test-python fuzz bench install clean

all: build

deps:
	@sh tools/deps.sh

# Then the default device's kernels into the cache, so that the first
# run compiles nothing (nothing to do without an OpenCL device; a failure
# only means that first runs compile their kernels).
build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCGRID_WERROR=$(WERROR) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@./$(BUILD)/cgrid cache warm || echo "cgrid cache warm failed: first runs compile their kernels"

demo: build
	./$(BUILD)/cgrid demo -o $(DEMO_OUT)

# The full suite on the reference path and the OpenCL device (warnings are
# errors), the release builds, every parser under libFuzzer for a bounded
# time, then the whole suite again under AddressSanitizer + UBSan (PoCL
# included).
check:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory build WERROR=ON
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	@$(MAKE) --no-print-directory test-python
	@$(MAKE) --no-print-directory check-noopencl
	@$(MAKE) --no-print-directory release-check
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(CHECK_FUZZ_SECONDS)
	@$(MAKE) --no-print-directory test-asan

# The library, the CLI and every test on the reference path alone: no
# OpenCL headers or loader (the *_opencl suites are not registered there).
NOOCL_BUILD ?= build-noocl
.PHONY: check-noopencl
check-noopencl: deps
	@cmake -S . -B $(NOOCL_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCGRID_WERROR=ON \
	  -DCGRID_WITH_OPENCL=OFF -DCGRID_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(NOOCL_BUILD) -j $(JOBS)
	cd $(NOOCL_BUILD) && ctest --output-on-failure -j $(JOBS)

# The library and the CLI as a packager builds them: Release (-O3) with gcc
# and with clang, default options plus -Werror.
release-check: deps
	@cmake -S . -B build-release -DCMAKE_BUILD_TYPE=Release -DCGRID_WERROR=ON \
	  -DCGRID_BUILD_TESTS=OFF -DCGRID_BUILD_BENCH=OFF >/dev/null
	cmake --build build-release -j $(JOBS) --target cgrid cgrid_cli
	@CC=clang cmake -S . -B build-release-clang -DCMAKE_BUILD_TYPE=Release -DCGRID_WERROR=ON \
	  -DCGRID_BUILD_TESTS=OFF -DCGRID_BUILD_BENCH=OFF >/dev/null
	cmake --build build-release-clang -j $(JOBS) --target cgrid cgrid_cli

test-asan: deps
	@cmake -S . -B $(ASAN_BUILD) -DCGRID_SANITIZE=ON -DCGRID_BUILD_BENCH=OFF \
	  -DCGRID_WERROR=ON -DCMAKE_BUILD_TYPE=Debug >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tools/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -LE 'opencl|slow'
	@# LeakSanitizer itself can crash at exit beside PoCL's threads: the
	@# OpenCL runs check memory errors and UB, the runs above also leaks.
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=0 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -L opencl -LE slow
	@$(MAKE) --no-print-directory test-api-fuzz

# `cgrid serve` fuzzed from its OpenAPI document by schemathesis (pinned, in
# a venv under the ASan build) against the ASan build's cgrid: a 5xx, an
# undocumented status or content type, a schema mismatch or a sanitizer
# report fails. Bounded: API_FUZZ_EXAMPLES per operation (about 40 s),
# API_FUZZ_SECONDS in all.
SCHEMATHESIS_PIN ?= schemathesis==4.32.5 hypothesis==6.175.0
API_FUZZ_EXAMPLES ?= 20
API_FUZZ_SECONDS ?= 90
ST_VENV = $(ASAN_BUILD)/st-venv
.PHONY: test-api-fuzz
test-api-fuzz: deps
	@[ -f $(ASAN_BUILD)/CMakeCache.txt ] || { echo "test-api-fuzz: configure $(ASAN_BUILD) first (make test-asan)"; exit 1; }
	@cmake --build $(ASAN_BUILD) -j $(JOBS) --target cgrid_cli
	@[ "$$(cat $(ST_VENV)/pin 2>/dev/null)" = "$(SCHEMATHESIS_PIN)" ] || { \
	  rm -rf $(ST_VENV) && python3 -m venv $(ST_VENV) && \
	  $(ST_VENV)/bin/pip install -q $(SCHEMATHESIS_PIN) && \
	  echo "$(SCHEMATHESIS_PIN)" >$(ST_VENV)/pin; }
	PATH=$(CURDIR)/$(ST_VENV)/bin:$$PATH ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  timeout $(API_FUZZ_SECONDS) sh tools/serve_fuzz.sh $(ASAN_BUILD)/cgrid \
	  examples/naca0012.yaml $(API_FUZZ_EXAMPLES)

# The Python package (python/, scikit-build-core over this CMake project)
# installed into a venv and its pytest suite; the wheel's CMake build folder
# is kept in $(PY_BUILD)/cmake, so a second run recompiles only what changed.
# pytest's exit 5 (no tests collected) fails like any other.
PY_BUILD ?= build-py
PYTHON ?= python3
test-python: deps
	@test -x $(PY_BUILD)/venv/bin/python || $(PYTHON) -m venv $(PY_BUILD)/venv
	$(PY_BUILD)/venv/bin/pip install -q --disable-pip-version-check cffi numpy pytest scipy openmdao
	$(PY_BUILD)/venv/bin/pip install -q --disable-pip-version-check --force-reinstall --no-deps \
	  --config-settings=build-dir=$(CURDIR)/$(PY_BUILD)/cmake ./python
	cd python/tests && CGRID_SOURCE_DIR=$(CURDIR) ../../$(PY_BUILD)/venv/bin/python -m pytest -q \
	  -p no:cacheprovider . || { rc=$$?; [ $$rc != 5 ] || echo "test-python: no tests collected" >&2; exit $$rc; }

bench: build
	for b in bench_smooth bench_solvers bench_interp bench_deform bench_ffd bench_vjp bench_coldstart \
	  bench_locate; do \
	  ./$(BUILD)/bench/$$b || exit 1; done

install: build
	cmake --install $(BUILD)
	@./$(BUILD)/cgrid cache warm || echo "cgrid cache warm failed: first runs compile their kernels"

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(NOOCL_BUILD) $(DEMO_OUT) build-release build-release-clang $(PY_BUILD)

# Each parser under libFuzzer for FUZZ_SECONDS (bounded), from its seeds.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 8
FUZZ_TARGETS := $(shell grep -E '^[a-z0-9_]+$$' fuzz/targets.txt)
fuzz: deps
	@CC=clang cmake -S . -B $(FUZZ_BUILD) -DCGRID_FUZZ=ON -DCGRID_BUILD_TESTS=OFF \
	  -DCGRID_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS)
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t; \
	  echo "fuzz $$t: $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tools/lsan.supp ./$(FUZZ_BUILD)/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 \
	    -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/ $(FUZZ_BUILD)/corpus/$$t fuzz/seeds/$$t 2>$(FUZZ_BUILD)/fuzz_$$t.log \
	    || { tail -40 $(FUZZ_BUILD)/fuzz_$$t.log; exit 1; }; \
	  grep -E 'stat::number_of_executed_units' $(FUZZ_BUILD)/fuzz_$$t.log || true; \
	done
