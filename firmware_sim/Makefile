# Builds the harness of one generated model, and a shared library of its generated functions
# (for loading from Python). `pcvcc build` calls it with absolute paths:
#
#   make -f firmware_sim/Makefile MODEL=sim GEN_DIR=/abs/generated/sim BUILD_DIR=/abs/build/sim
#
# Run by hand from anywhere, the defaults build this checkout's generated/sim into build/sim.
# Outputs: $(BUILD_DIR)/$(MODEL)_harness and $(BUILD_DIR)/lib$(MODEL).so.

MODEL ?= sim
FIRMWARE_DIR := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
ROOT := $(patsubst %/,%,$(dir $(FIRMWARE_DIR)))
GEN_DIR ?= $(ROOT)/generated/$(MODEL)
BUILD_DIR ?= $(ROOT)/build/$(MODEL)

WARNINGS := -std=c99 -Wall -Wextra -Werror -pedantic
OPT ?= -O2
# CasADi's generated functions leave some parameters (iw, w, mem) unused by design.
GENERATED_CFLAGS := $(WARNINGS) $(OPT) -Wno-unused-parameter -fPIC
HARNESS_CFLAGS := $(WARNINGS) $(OPT)

GEN_SRC := $(sort $(wildcard $(GEN_DIR)/$(MODEL)_*.c))
GEN_HDR := $(sort $(wildcard $(GEN_DIR)/$(MODEL)_*.h))
GEN_OBJ := $(patsubst $(GEN_DIR)/%.c,$(BUILD_DIR)/%.o,$(GEN_SRC))
HARNESS := $(BUILD_DIR)/$(MODEL)_harness
LIBRARY := $(BUILD_DIR)/lib$(MODEL).so

ifeq ($(GEN_SRC),)
$(error no generated C for model '$(MODEL)' in $(GEN_DIR): run `pcvcc generate` first)
endif

.PHONY: all clean
.DELETE_ON_ERROR:

all: $(HARNESS) $(LIBRARY)

$(BUILD_DIR):
	mkdir -p $@

# Position-independent objects serve both the harness and the shared library: one compile each.
$(BUILD_DIR)/%.o: $(GEN_DIR)/%.c $(GEN_HDR) | $(BUILD_DIR)
	$(CC) $(GENERATED_CFLAGS) -c $< -o $@

$(BUILD_DIR)/harness.o: $(FIRMWARE_DIR)/harness.c $(GEN_HDR) | $(BUILD_DIR)
	$(CC) $(HARNESS_CFLAGS) -I$(GEN_DIR) -DPCVCC_CONFIG_H='"$(MODEL)_config.h"' -c $< -o $@

$(HARNESS): $(BUILD_DIR)/harness.o $(GEN_OBJ)
	$(CC) $(HARNESS_CFLAGS) -o $@ $^ -lm

$(LIBRARY): $(GEN_OBJ)
	$(CC) -shared -o $@ $^ -lm

clean:
	rm -rf $(BUILD_DIR)

# Benchmark programs of `pcvcc bench` (not part of all): the step timed per call, and
# CasADi's qrqp code-generated for Eq. 12 (QP_DIR holds bench_qrqp.c/.h, written by pcvcc bench).
BENCH_STEP := $(BUILD_DIR)/$(MODEL)_bench_step
QP_DIR ?= $(BUILD_DIR)/qrqp
BENCH_QP := $(BUILD_DIR)/$(MODEL)_bench_qp

.PHONY: bench bench-qp
bench: $(BENCH_STEP)
bench-qp: $(BENCH_QP)

$(BUILD_DIR)/bench_step.o: $(FIRMWARE_DIR)/bench_step.c $(GEN_HDR) | $(BUILD_DIR)
	$(CC) $(HARNESS_CFLAGS) -I$(GEN_DIR) -DPCVCC_CONFIG_H='"$(MODEL)_config.h"' -c $< -o $@

$(BENCH_STEP): $(BUILD_DIR)/bench_step.o $(GEN_OBJ)
	$(CC) $(HARNESS_CFLAGS) -o $@ $^ -lm

$(BUILD_DIR)/bench_qrqp.o: $(QP_DIR)/bench_qrqp.c $(QP_DIR)/bench_qrqp.h | $(BUILD_DIR)
	$(CC) $(GENERATED_CFLAGS) -Wno-unused-variable -Wno-unused-function -c $< -o $@

$(BUILD_DIR)/bench_qp.o: $(FIRMWARE_DIR)/bench_qp.c $(QP_DIR)/bench_qrqp.h | $(BUILD_DIR)
	$(CC) $(HARNESS_CFLAGS) -I$(QP_DIR) -c $< -o $@

$(BENCH_QP): $(BUILD_DIR)/bench_qp.o $(BUILD_DIR)/bench_qrqp.o
	$(CC) $(HARNESS_CFLAGS) -o $@ $^ -lm
