# The two entry points of README.md.
BUILD ?= build
PY ?= /usr/bin/python3
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps build demo test bench clean format sanitize fuzz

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

# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (stb included: it is
# compiled in the project), in build-sanitize (docs/security.md).
SANITIZE_FLAGS = -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
sanitize: deps
	cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython3_EXECUTABLE=$(PY) \
	  -DRABRL_BUILD_TESTS=ON -DRABRL_BUILD_BENCH=OFF -DRABRL_BUILD_PYTHON=OFF \
	  -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="$(SANITIZE_FLAGS)" $(CMAKE_FLAGS)
	cmake --build build-sanitize -j $(JOBS)
	cd build-sanitize && UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS)

# A long run of the readers' fuzzer (tests/fuzz_readers_test.cpp); ITERATIONS per reader.
ITERATIONS ?= 20000
fuzz: build
	RABRL_FUZZ_ITERATIONS=$(ITERATIONS) $(BUILD)/tests/fuzz_readers_test

format:
	clang-format -i include/rabrl/*.h src/*.cpp src/io/*.cpp apps/*.cpp apps/*.h tests/*.cpp tests/*.h bench/*.cpp

clean:
	rm -rf $(BUILD)
