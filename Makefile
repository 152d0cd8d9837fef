# The front door of the RoboTenis controller. CMake is the build; these are the
# short names for what users do. Every target installs missing Debian packages first.
#
#   make run     build, then the main job
#   make test    build, then every test suite (CTest)
#   make bench   build, then the timing benchmarks (writes build/host/bench.json)
#   make build   the host build only, into build/host/
#   make asan    the tests again with AddressSanitizer + UBSan, in build/asan/
#   make lint    cppcheck, the layout check (tools/format.sh --check) and clang-tidy
#                (.clang-tidy) over the host build's sources; all in tools/lint.sh
#   make format  lay out every C++ file as .clang-format says
#   make target  cross-build for a 64-bit Arm Linux board into build/target/ (static binaries),
#                then a smoke test of them under qemu-aarch64
#   make package the Debian packages for amd64 and arm64 into build/package/, checked with lintian,
#                their systemd units with systemd-analyze verify
#   make mcu     the Cortex-M7 images into build/mcu/, then their tests under QEMU (CTest label mcu)

BUILD_DIR ?= build/host
JOBS ?= 2
CMAKE_FLAGS ?=
ifeq ($(CI),true)
  CMAKE_FLAGS += -DROBOTENIS_WERROR=ON
endif

.PHONY: all deps build run test bench asan lint format target package mcu clean

all: build

deps:
	@tools/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD_DIR) -j$(JOBS)

run: build
	@tools/run.sh $(BUILD_DIR)

test: build
	@ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: build
	@$(BUILD_DIR)/bin/robotenis_bench --json $(BUILD_DIR)/bench.json

asan: deps
	@cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DROBOTENIS_SANITIZE=ON $(CMAKE_FLAGS) >/dev/null
	@cmake --build build/asan -j$(JOBS)
	@ctest --test-dir build/asan --output-on-failure -j$(JOBS) -LE "vm|mcu"

lint: deps
	@BUILD_DIR=$(BUILD_DIR) JOBS=$(JOBS) CMAKE_FLAGS="$(CMAKE_FLAGS)" tools/lint.sh

format:
	@tools/format.sh

mcu: build
	@tools/mcu/build.sh $(BUILD_DIR) build/mcu
	@ctest --test-dir $(BUILD_DIR) -L mcu --output-on-failure

target:
	@tools/install-deps.sh --target
	@cmake -S . -B build/target -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64-linux-gnu.cmake \
	  -DCMAKE_BUILD_TYPE=Release -DROBOTENIS_BUILD_TESTS=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build build/target -j$(JOBS)
	@tools/check_target.sh build/target build/host

package: build
	@tools/install-deps.sh --package
	@cmake -S . -B build/package/arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64-linux-gnu.cmake \
	  -DROBOTENIS_TARGET_STATIC=OFF -DCMAKE_BUILD_TYPE=Release -DROBOTENIS_BUILD_TESTS=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build build/package/arm64 -j$(JOBS)
	@tools/package/build_deb.sh $(BUILD_DIR)/bin amd64 build/package
	@tools/package/build_deb.sh build/package/arm64/bin arm64 build/package $(BUILD_DIR)/bin
	@tools/package/verify_units.sh build/package/robotenis_*_amd64.deb
	@tools/package/check_package.sh $(BUILD_DIR)/bin build/package/robotenis_*_amd64.deb build/package/robotenis_*_arm64.deb

clean:
	rm -rf build
