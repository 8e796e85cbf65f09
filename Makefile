# The README's two commands: `make demo` and `make test`. Both install what is missing first.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: setup configure build demo test bench clean format test-asan fuzz

setup:
	@bash scripts/setup.sh

configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) > $(BUILD).configure.log 2>&1 \
	  || (cat $(BUILD).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 1800

bench: build
	@bash scripts/bench.sh $(BUILD)

# Sanitizer run (docs/safety.md): the whole project and test suite under ASan + UBSan (gcc, -O1),
# in its own build directory. Not part of `make test`: it takes much longer.
ASAN_BUILD ?= build-asan
test-asan: setup
	@mkdir -p $(ASAN_BUILD) && cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
	  -DSEPMON_SANITIZE=ON -DSEPMON_BUILD_BENCH=OFF > $(ASAN_BUILD)/configure.log 2>&1 \
	  || (cat $(ASAN_BUILD)/configure.log; exit 1)
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	@cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ctest --output-on-failure -j $(JOBS) --timeout 3600

# libFuzzer targets (tests/fuzz, clang, ASan + UBSan): each runs FUZZ_SECONDS on its seed corpus.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz: setup
	@mkdir -p $(FUZZ_BUILD) && CC=clang CXX=clang++ cmake -S tests/fuzz -B $(FUZZ_BUILD) \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo > $(FUZZ_BUILD)/configure.log 2>&1 \
	  || (cat $(FUZZ_BUILD)/configure.log; exit 1)
	@cmake --build $(FUZZ_BUILD) --target fuzz_targets -j $(JOBS)
	@bash tests/fuzz/run_fuzzers.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

format:
	@find include src geometry perception apps tests -name '*.[ch]pp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD) $(BUILD).configure.log
