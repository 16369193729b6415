# The two commands a user needs: `make run` and `make test`.
BUILD ?= build
JOBS  ?= $(shell nproc)

.PHONY: all deps build binary run install test test-sanitize fuzz bench update-golden mutate coverage clean
FUZZ_SECONDS ?= 60
FUZZ_TARGETS = spec state policy_csv policy_yaml policy_json policy_npy seeds checkpoint onnx_info batch_files report \
  process_protocol

all: build

deps:
	@scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# Only the binary, quietly: the compiler's output is shown when it fails.
binary: deps
	@mkdir -p $(BUILD)
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >$(BUILD)/make-run.log 2>&1 || { cat $(BUILD)/make-run.log; exit 1; }
	@test -x $(BUILD)/rrcf || echo "building $(BUILD)/rrcf (a few minutes the first time; the log is $(BUILD)/make-run.log)" >&2
	@cmake --build $(BUILD) --target rrcf -j $(JOBS) >>$(BUILD)/make-run.log 2>&1 || { tail -n 60 $(BUILD)/make-run.log; exit 1; }

# The binary, its man page and bash completion, and the example specs and
# policies, under PREFIX (DESTDIR is honoured); builds no test.
PREFIX ?= /usr/local
install: binary
	@cmake --build $(BUILD) --target rrcf_docs -j $(JOBS) >>$(BUILD)/make-run.log 2>&1 || { tail -n 60 $(BUILD)/make-run.log; exit 1; }
	@cmake --install $(BUILD) --prefix $(PREFIX)

# Explain one Taxi-v3 decision with the shipped optimal policy.
run: binary
	@$(BUILD)/rrcf explain --spec configs/taxi-v3.yaml --policy policies/taxi-v3/optimal.csv --state 0,1,2,1 --format text

# Each skipped entry's reason is printed after the run (ctest shows it only with -V).
test: build
	@scripts/install-deps.sh --with-tests
	@status=0; ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) || status=$$?; \
	  grep -h "^skip " $(BUILD)/Testing/Temporary/LastTest.log 2>/dev/null | sed 's/^/skipped: /' || true; exit $$status

# Rewrites tests/golden from the current binary and says which files changed
# (tests only compare against them).
update-golden: build
	@/usr/bin/python3 tests/e2e/golden.py $(BUILD)/rrcf $(CURDIR)

# The whole suite under AddressSanitizer + UndefinedBehaviorSanitizer.
test-sanitize: deps
	@scripts/install-deps.sh --with-tests
	@cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRRCF_SANITIZE=ON >/dev/null
	@cmake --build build-sanitize -j $(JOBS)
	@ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ctest --test-dir build-sanitize --output-on-failure -j $(JOBS)

# Line and branch coverage of the whole suite, per layer (gcovr, from Debian):
# build-coverage/coverage.txt, and the functions no test reaches.
coverage: deps
	@scripts/install-deps.sh --with-tests --with-coverage
	@cmake -S . -B build-coverage -DCMAKE_BUILD_TYPE=Debug -DRRCF_COVERAGE=ON >/dev/null
	@cmake --build build-coverage -j $(JOBS)
	@find build-coverage -name '*.gcda' -delete
	@# Tests that cap the file size (RLIMIT_FSIZE stands in for a full disk) fail here only because gcov's own
	@# .gcda writes fail under the cap: listed, not fatal to the report.
	@ctest --test-dir build-coverage -j $(JOBS) >build-coverage/ctest.log 2>&1 || grep -A5 "tests FAILED" build-coverage/ctest.log
	@/usr/bin/python3 tools/coverage.py $(CURDIR) build-coverage | tee build-coverage/coverage.txt

# libFuzzer on every loader, FUZZ_SECONDS each; new inputs go to build-fuzz/corpus,
# crashes to build-fuzz/crash-* (copy them into tests/fuzz/regressions/<target>/).
fuzz: deps
	@scripts/install-deps.sh --with-fuzz
	@CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRRCF_FUZZ=ON >/dev/null
	@cmake --build build-fuzz -j $(JOBS)
	@set -e; for t in $(FUZZ_TARGETS); do \
	  mkdir -p build-fuzz/corpus/$$t; rm -f build-fuzz/crash-$$t-*; echo "fuzz $$t for $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=0 build-fuzz/tests/fuzz/fuzz_$$t build-fuzz/corpus/$$t tests/fuzz/corpus/$$t \
	    -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -timeout=10 -artifact_prefix=build-fuzz/crash-$$t- \
	    -print_final_stats=1 2>&1 | grep -E "stat::number_of_executed_units|ERROR|SUMMARY" || true; \
	  ls build-fuzz/crash-$$t-* >/dev/null 2>&1 && { echo "crash in $$t"; exit 1; } || true; \
	done

# The mutation score (tools/mutate.py): a list of one-line bugs, each built in a
# scratch copy (build-mutate/) and run against the suite. Slow; not part of make test
# (its list is: ctest's mutants_apply). FAST=1 runs per mutant only the unit tests
# and its layer's entries; ONLY='a|b' picks mutants by file or description.
mutate: deps
	@/usr/bin/python3 tools/mutate.py $(CURDIR) $(if $(filter 1,$(FAST)),--fast) $(if $(ONLY),--only '$(ONLY)')

# Benchmarks (bench/run.py and the others below): write bench/*.md and bench/*.json.
# Only the binaries they run are built (not the tests).
bench: deps
	@scripts/install-deps.sh --with-bench
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) --target rrcf rrcf_bench_inference rrcf_bench_protocol rrcf_bench_backends rrcf_bench_linked -j $(JOBS)
	/usr/bin/python3 bench/run.py $(BUILD)
	/usr/bin/python3 bench/constraints.py $(BUILD)
	/usr/bin/python3 bench/protocol.py $(BUILD)
	/usr/bin/python3 bench/atlas.py $(BUILD)
	/usr/bin/python3 bench/start.py $(BUILD)
	/usr/bin/python3 bench/mask.py $(BUILD)
	/usr/bin/python3 bench/backends.py $(BUILD)
	/usr/bin/python3 bench/fill_words.py $(BUILD)
	/usr/bin/python3 bench/bounds.py $(BUILD)
	@test -x $(BUILD)/python-venv/bin/python || { echo "bench/python.py skipped: make test installs the package into $(BUILD)/python-venv"; exit 0; }; \
	  cd bench && ../$(BUILD)/python-venv/bin/python python.py ../$(BUILD)

clean:
	rm -rf $(BUILD)
