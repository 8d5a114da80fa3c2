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
