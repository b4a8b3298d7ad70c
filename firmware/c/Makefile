# stewart-hil C implementation: portable C99 protocol + PID library, a host controller, tests.
#
#   make            library + host controller (system gcc)          -> build/host/
#   make arm        library for the Cortex-M33 (arm-none-eabi-gcc)  -> build/arm/
#   make test       C unit tests under ASan/UBSan, the differential test against the Rust
#                   session (needs cargo), the pty end-to-end test, and the digital twin in
#                   closed loop with the C controller over a pty (twin-test)
#   make bench      median time of a lockstep round trip and of one PID update (host)
#   make clean      remove build/
#
# -ffp-contract=off keeps a*b+c as two roundings (no FMA), as the Rust firmware does, so the
# voltages are bit-identical to stewart-control's on both x86-64 and the Cortex-M33 FPU.

CC        = gcc
ARM_CC    ?= arm-none-eabi-gcc
AR        = ar
ARM_AR    ?= arm-none-eabi-ar
PYTHON    ?= python3

WARNINGS  := -Wall -Wextra -Werror -pedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
COMMON    := -std=c99 $(WARNINGS) -ffp-contract=off -Iinclude
# The library also builds clean of implicit conversions (every narrowing is an explicit cast).
LIB_WARNINGS := -Wconversion -Wsign-conversion -Wcast-qual -Wdouble-promotion
HOST_CFLAGS := $(COMMON) -O2 -g
ARM_CFLAGS  := $(COMMON) $(LIB_WARNINGS) -O2 -mcpu=cortex-m33 -mthumb -mfloat-abi=hard -mfpu=fpv5-sp-d16 \
               -ffreestanding -fno-builtin -ffunction-sections -fdata-sections
TEST_CFLAGS := $(COMMON) -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined \
               -fno-sanitize-recover=all

LIB_SOURCES := src/stewart_control.c src/stewart_pid.c src/stewart_open_loop.c \
               src/stewart_controller.c src/stewart_protocol.c src/stewart_session.c
HEADERS     := $(wildcard include/*.h) src/stewart_bytes.h
VECTORS     ?= ../protocol/test-vectors/frames.json
PIPELINED_VECTORS ?= ../protocol/test-vectors/pipelined.json

HOST_OBJS := $(LIB_SOURCES:src/%.c=build/host/%.o)
ARM_OBJS  := $(LIB_SOURCES:src/%.c=build/arm/%.o)
TEST_OBJS := $(LIB_SOURCES:src/%.c=build/test/%.o)
TESTS     := build/test/test_vectors build/test/test_pid build/test/test_decoder_robustness \
             build/test/test_session build/test/test_differential build/test/test_pipelined
CARGO     ?= cargo
# e.g. CARGO_FLAGS=--offline where the crates are already in the local cache; ci/build-c.sh passes
# the selection of `cargo test --workspace` (see there)
CARGO_FLAGS ?=
# The Rust host tools (tests/differential, a member of the root workspace) build into the
# workspace's target directory (CARGO_TARGET_DIR when set).
RUST_TOOLS = $(shell $(CARGO) metadata --format-version 1 --no-deps --manifest-path tests/differential/Cargo.toml \
               | $(PYTHON) -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')/release
DIFF_SEED ?= 20261213
DIFF_SESSIONS ?= 3000

.PHONY: all host arm test unit-test differential-test twin-test e2e-test bench clean
all: host
host: build/host/libstewart.a build/host/stewart_c_controller
arm: build/arm/libstewart.a build/arm/link_check.elf

build/host/%.o: src/%.c $(HEADERS) | build/host
	$(CC) $(HOST_CFLAGS) $(LIB_WARNINGS) -c $< -o $@
build/host/libstewart.a: $(HOST_OBJS)
	$(AR) rcs $@ $^
build/host/stewart_c_controller: host/stewart_c_controller.c build/host/libstewart.a
	$(CC) $(HOST_CFLAGS) $< build/host/libstewart.a -o $@

build/arm/%.o: src/%.c $(HEADERS) | build/arm
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@
build/arm/libstewart.a: $(ARM_OBJS)
	$(ARM_AR) rcs $@ $^
# Links the library bare metal with libgcc only (-nostdlib): nothing from a C library is needed.
build/arm/link_check.elf: tests/arm_link_check.c build/arm/libstewart.a
	$(ARM_CC) $(ARM_CFLAGS) -nostdlib -Wl,--gc-sections -Wl,-e,_start $< build/arm/libstewart.a \
	    -lgcc -o $@

build/test/%.o: src/%.c $(HEADERS) | build/test
	$(CC) $(TEST_CFLAGS) -c $< -o $@
build/test/test_vectors: tests/test_vectors.c tests/json_mini.c tests/json_mini.h $(TEST_OBJS)
	$(CC) $(TEST_CFLAGS) tests/test_vectors.c tests/json_mini.c $(TEST_OBJS) -o $@
build/test/test_pipelined: tests/test_pipelined.c tests/json_mini.c tests/json_mini.h $(TEST_OBJS)
	$(CC) $(TEST_CFLAGS) tests/test_pipelined.c tests/json_mini.c $(TEST_OBJS) -o $@
build/test/test_%: tests/test_%.c tests/check.h $(TEST_OBJS)
	$(CC) $(TEST_CFLAGS) $< $(TEST_OBJS) -o $@

unit-test: $(TESTS)
	build/test/test_vectors $(VECTORS)
	build/test/test_pipelined $(PIPELINED_VECTORS)
	build/test/test_pid
	build/test/test_decoder_robustness
	build/test/test_session

# Random streams through the Rust reference (tests/differential) and the C session: same replies.
differential-test: build/test/test_differential
	$(CARGO) build --quiet --release $(CARGO_FLAGS) --manifest-path tests/differential/Cargo.toml
	$(RUST_TOOLS)/stewart-c-differential $(DIFF_SEED) $(DIFF_SESSIONS) build/differential
	build/test/test_differential build/differential

# The digital twin (stewart-model) in closed loop with the C controller over a pty, checked
# against the same loop with the Rust session in-process (tests/differential/src/bin/twin.rs).
twin-test: build/host/stewart_c_controller
	$(CARGO) build --quiet --release $(CARGO_FLAGS) --manifest-path tests/differential/Cargo.toml
	tests/with_pty_controller.sh build/host/stewart_c_controller \
	    $(RUST_TOOLS)/stewart-c-twin --device @PLANT@

e2e-test: build/host/stewart_c_controller
	$(PYTHON) tests/pty_plant.py --controller build/host/stewart_c_controller --vectors $(VECTORS)

test: unit-test differential-test e2e-test twin-test

# Timing of a lockstep round trip and of the PID (prints medians; not part of `test`).
build/host/bench: tests/bench.c build/host/libstewart.a
	$(CC) $(HOST_CFLAGS) $< build/host/libstewart.a -o $@
bench: build/host/bench
	build/host/bench

build/host build/arm build/test:
	mkdir -p $@

clean:
	rm -rf build
