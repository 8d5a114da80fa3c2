# Installed as part of pcvcc.firmware_sim. Builds the harness of one generated model, and a
# shared library of its generated functions (for loading from Python), from the folders of
# runtime/ (what a firmware links), world/ (the simulated plant and tasks), host/ (the host's
# tools) and harness/; the bench targets add bench/. `pcvcc build` calls it with absolute paths:
#
#   make -f firmware_sim/Makefile MODEL=sim GEN_DIR=/abs/generated/sim BUILD_DIR=/abs/build/sim
#
# Run by hand from a checkout, the defaults build its generated/sim into build/sim.
# Outputs: $(BUILD_DIR)/$(MODEL)_harness and $(BUILD_DIR)/lib$(MODEL).so.

MODEL ?= sim
FIRMWARE_DIR := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
ROOT := $(patsubst %/,%,$(dir $(FIRMWARE_DIR)))
GEN_DIR ?= $(ROOT)/generated/$(MODEL)
BUILD_DIR ?= $(ROOT)/build/$(MODEL)

# the flags of every build, written once (the FMU and the cross builds read the same file)
include $(FIRMWARE_DIR)/flags.mk
WARNINGS := $(PCVCC_WARNINGS)
OPT ?= $(PCVCC_OPT)
GENERATED_CFLAGS := $(WARNINGS) $(OPT) $(PCVCC_GENERATED) -fPIC
# the folders of the hand-written C, one per product (see each folder's README.md)
RUNTIME_DIR := $(FIRMWARE_DIR)/runtime
WORLD_DIR := $(FIRMWARE_DIR)/world
HOST_DIR := $(FIRMWARE_DIR)/host
HARNESS_DIR := $(FIRMWARE_DIR)/harness
BENCH_DIR := $(FIRMWARE_DIR)/bench
# The hand-written C sees the generated headers (pcvcc_model.h) and its own, nothing else.
HAND_CFLAGS := $(WARNINGS) $(OPT) -I$(GEN_DIR) -I$(RUNTIME_DIR) -I$(WORLD_DIR) -I$(HOST_DIR)

GEN_SRC := $(sort $(wildcard $(GEN_DIR)/$(MODEL)_*.c))
GEN_HDR := $(sort $(wildcard $(GEN_DIR)/$(MODEL)_*.h)) $(GEN_DIR)/pcvcc_model.h $(GEN_DIR)/pcvcc_sim.h
GEN_OBJ := $(patsubst $(GEN_DIR)/%.c,$(BUILD_DIR)/%.o,$(GEN_SRC))
RUNTIME_HDR := $(FIRMWARE_DIR)/flags.mk $(RUNTIME_DIR)/pcvcc_runtime.h $(WORLD_DIR)/pcvcc_tasks.h $(WORLD_DIR)/pcvcc_world.h \
               $(HOST_DIR)/pcvcc_host.h
RUNTIME_OBJ := $(BUILD_DIR)/pcvcc_runtime.o $(BUILD_DIR)/pcvcc_tasks.o $(BUILD_DIR)/pcvcc_world.o
HOST_OBJ := $(BUILD_DIR)/pcvcc_host.o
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

# The hand-written runtime, world, host tools and programs: one pattern rule per folder, the
# objects side by side in BUILD_DIR (the file names are unique across the folders).
define HAND_OBJECT
$$(BUILD_DIR)/%.o: $(1)/%.c $$(GEN_HDR) $$(RUNTIME_HDR) | $$(BUILD_DIR)
	$$(CC) $$(HAND_CFLAGS) -c $$< -o $$@
endef
$(foreach dir,$(RUNTIME_DIR) $(WORLD_DIR) $(HOST_DIR) $(HARNESS_DIR) $(BENCH_DIR),$(eval $(call HAND_OBJECT,$(dir))))

$(HARNESS): $(BUILD_DIR)/harness.o $(RUNTIME_OBJ) $(HOST_OBJ) $(GEN_OBJ)
	$(CC) $(OPT) -o $@ $^ -lm

$(LIBRARY): $(GEN_OBJ)
	$(CC) -shared -o $@ $^ -lm

clean:
	rm -rf $(BUILD_DIR)

# Benchmark programs of `pcvcc bench` (not part of all): the step timed per call, a task's path
# evaluated for callgrind, and CasADi's qrqp code-generated for Eq. 12 (QP_DIR holds
# bench_qrqp.c/.h, written by pcvcc bench).
BENCH_STEP := $(BUILD_DIR)/$(MODEL)_bench_step
QP_DIR ?= $(BUILD_DIR)/qrqp
BENCH_QP := $(BUILD_DIR)/$(MODEL)_bench_qp
BENCH_PATH := $(BUILD_DIR)/$(MODEL)_bench_path

.PHONY: bench bench-qp bench-path
bench: $(BENCH_STEP)
bench-qp: $(BENCH_QP)
bench-path: $(BENCH_PATH)

$(BENCH_STEP): $(BUILD_DIR)/bench_step.o $(RUNTIME_OBJ) $(HOST_OBJ) $(GEN_OBJ)
	$(CC) $(OPT) -o $@ $^ -lm

# a task's desired path evaluated over its duration, for callgrind's count per evaluation
$(BENCH_PATH): $(BUILD_DIR)/bench_path.o $(RUNTIME_OBJ) $(HOST_OBJ) $(GEN_OBJ)
	$(CC) $(OPT) -o $@ $^ -lm

# CasADi's own qrqp runtime: its helpers (casadi_qp_setup, casadi_qr, ...) are external functions
# without prototypes, which the one flag set's -Wmissing-prototypes refuses in our generated code
$(BUILD_DIR)/bench_qrqp.o: $(QP_DIR)/bench_qrqp.c $(QP_DIR)/bench_qrqp.h | $(BUILD_DIR)
	$(CC) $(GENERATED_CFLAGS) -Wno-unused-variable -Wno-unused-function -Wno-missing-prototypes -c $< -o $@

$(BUILD_DIR)/bench_qp.o: $(BENCH_DIR)/bench_qp.c $(QP_DIR)/bench_qrqp.h $(HOST_DIR)/pcvcc_host.h | $(BUILD_DIR)
	$(CC) $(WARNINGS) $(OPT) -I$(QP_DIR) -I$(HOST_DIR) -c $< -o $@

$(BENCH_QP): $(BUILD_DIR)/bench_qp.o $(HOST_OBJ) $(BUILD_DIR)/bench_qrqp.o
	$(CC) $(OPT) -o $@ $^ -lm
