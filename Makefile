# Thin wrapper: installs missing Debian packages, then configures, builds
# and runs with CMake. `make demo` is the main job, `make check` the tests.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_OUT ?= demo-out
CHECK_FUZZ_SECONDS ?= 8

.PHONY: all deps build demo check test-asan fuzz bench install clean

all: build

deps:
	@sh tools/deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	./$(BUILD)/cgrid demo -o $(DEMO_OUT)

# The full suite on the reference path and the OpenCL device, every parser
# under libFuzzer for a bounded time, then the whole suite again under
# AddressSanitizer + UBSan (PoCL included).
check: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(CHECK_FUZZ_SECONDS)
	@$(MAKE) --no-print-directory test-asan

test-asan: deps
	@cmake -S . -B $(ASAN_BUILD) -DCGRID_SANITIZE=ON -DCGRID_BUILD_BENCH=OFF \
	  -DCMAKE_BUILD_TYPE=Debug >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tools/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -LE opencl
	@# LeakSanitizer itself can crash at exit beside PoCL's threads: the
	@# OpenCL runs check memory errors and UB, the runs above also leaks.
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=0 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -L opencl

bench: build
	for b in bench_smooth bench_solvers bench_interp bench_deform bench_ffd bench_vjp; do \
	  ./$(BUILD)/bench/$$b || exit 1; done

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(DEMO_OUT)

# Each parser under libFuzzer for FUZZ_SECONDS (bounded), from its seeds.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 8
fuzz: deps
	@CC=clang cmake -S . -B $(FUZZ_BUILD) -DCGRID_FUZZ=ON -DCGRID_BUILD_TESTS=OFF \
	  -DCGRID_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS)
	@for t in points su2 su2_surface stl plot3d npy yaml dv cgns prm; do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t; \
	  echo "fuzz $$t: $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tools/lsan.supp ./$(FUZZ_BUILD)/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 \
	    -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/ $(FUZZ_BUILD)/corpus/$$t fuzz/seeds/$$t 2>$(FUZZ_BUILD)/fuzz_$$t.log \
	    || { tail -40 $(FUZZ_BUILD)/fuzz_$$t.log; exit 1; }; \
	  grep -E 'stat::number_of_executed_units' $(FUZZ_BUILD)/fuzz_$$t.log || true; \
	done
