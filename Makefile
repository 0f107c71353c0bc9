# The two entry points of README.md.
BUILD ?= build
PY ?= /usr/bin/python3
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps build demo test bench clean format

deps:
	./scripts/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=$(PY) \
	  -DRABRL_BUILD_TESTS=ON -DRABRL_BUILD_BENCH=ON $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS)

# The demo builds what it runs: the library and the command line (not the tests or benchmarks).
demo: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=$(PY) \
	  -DRABRL_BUILD_TESTS=OFF -DRABRL_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS) --target rabrl_cli
	./scripts/demo.sh $(BUILD)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	./scripts/bench.sh $(BUILD)

format:
	clang-format -i include/rabrl/*.h src/*.cpp src/io/*.cpp apps/*.cpp apps/*.h tests/*.cpp tests/*.h bench/*.cpp

clean:
	rm -rf $(BUILD)
