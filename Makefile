# Thin wrapper: every target installs missing Debian packages, configures and builds first.
#   make demo   - run the main job on the bundled data
#   make test   - run the whole test suite
#   make bench  - run the benchmarks
#   make sanitize - the unit and integration tests under ASan + UBSan (build-sanitize/; CI runs it)
BUILD_DIR ?= build
JOBS ?= 2
# CI (the CI variable set, as CI services set it) builds with warnings as errors.
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release $(if $(CI),-DOPO_WERROR=ON)

.PHONY: deps configure build demo test bench sanitize clean

deps:
	@bash scripts/install_deps.sh

configure: deps
	@test -f $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)

build: configure
	@cmake --build $(BUILD_DIR) -j$(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD_DIR)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j$(JOBS)

bench: build
	@bash scripts/bench.sh $(BUILD_DIR)

sanitize: deps
	@JOBS=$(JOBS) bash scripts/sanitize.sh

clean:
	rm -rf $(BUILD_DIR)
