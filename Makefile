# The two commands a user needs: `make run` and `make test`.
BUILD ?= build
JOBS  ?= $(shell nproc)

.PHONY: all deps build run test bench clean

all: build

deps:
	@scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# Explain one Taxi-v3 decision with the shipped optimal policy.
run: build
	$(BUILD)/rrcf explain --spec configs/taxi-v3.yaml --policy policies/taxi-v3/optimal.csv --state 0,1,2,1 --format text

test: build
	@ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# Benchmarks (bench/run.py): writes bench/results.md and bench/results.json.
bench: build
	@scripts/install-deps.sh --with-bench
	/usr/bin/python3 bench/run.py $(BUILD)

clean:
	rm -rf $(BUILD)
