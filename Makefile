# Robot control stack: firmware (C11), host simulator and library (C++17),
# LCM types, identification, tests. Non-recursive make: each folder adds its
# rules in rules.mk. `make run` is the main job, `make test` the test suite.
SHELL := /bin/bash
.DEFAULT_GOAL := all

BUILD ?= build
JOBS  ?= $(shell nproc 2>/dev/null || echo 2)
# Parallel by default; `make -j1` (or any -j) on the command line wins.
ifeq (,$(filter -j%,$(MAKEFLAGS)))
MAKEFLAGS += -j$(JOBS)
endif
OUT   ?= out
PY    ?= /usr/bin/python3
CC    ?= gcc
CXX   ?= g++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

OPT      ?= -O2 -g
WARN      = -Wall -Wextra -Werror
CFLAGS   := -std=c11 $(OPT) $(WARN) -MMD -MP -D_POSIX_C_SOURCE=200809L $(EXTRA_CFLAGS)
# -Wno-maybe-uninitialized: GCC 12 false positives inside Eigen 3.4 products.
CXXFLAGS := -std=c++17 $(OPT) $(WARN) -Wno-maybe-uninitialized -MMD -MP -I/usr/include/eigen3 $(EXTRA_CXXFLAGS)
LDFLAGS  := $(EXTRA_LDFLAGS)
# What a program linking librcs_host.a needs besides: glibc's vector math
# (rcs/vec_math.hpp).
HOST_LDLIBS := -lmvec -lm

BIN := $(BUILD)/bin
LIB := $(BUILD)/lib
OBJ := $(BUILD)/obj
GEN := $(BUILD)/gen

# Debian 12 packages the build, the main job and the tests need.
DEB_PKGS := build-essential pkg-config liblcm-dev liblcm-bin libglib2.0-dev libeigen3-dev \
            libgtest-dev libbenchmark-dev libceres-dev gcc-arm-none-eabi libnewlib-arm-none-eabi \
            python3 python3-numpy python3-matplotlib python3-pytest python3-venv can-utils \
            qemu-system-x86 qemu-system-arm busybox-static xz-utils iproute2 clang-14 libclang-rt-14-dev \
            cmake ninja-build default-jdk liblcm-java libjchart2d-java xvfb xdotool x11-apps

ALL_TARGETS :=
TEST_BINS   :=

include lcmtypes/rules.mk
include lcmtypes/spy.mk
include firmware/rules.mk
include firmware/can/rules.mk
include firmware/mcu/rules.mk
include host/mcu_bridge/rules.mk
include host/rules.mk
include host/batch/rules.mk
include host/python/rules.mk
include identification/rules.mk
include tests/rules.mk
include tests/hil/rules.mk
include host/bench/bench.mk
include host/tools/ident.mk
include tests/fuzz/rules.mk
include host/tools/soak.mk

.PHONY: all deps run test check bench clean hil fuzz fuzz-ci soak
all: $(ALL_TARGETS)

# Installs what is missing when root, otherwise prints the exact command.
deps:
	@missing=""; for p in $(DEB_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "deps: installing$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null || exit 1; \
	  else \
	    echo "Missing Debian packages. Run:"; echo "  sudo apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi

# The main job: the paper scenarios (host/scenarios) end to end over LCM, each
# `rcs-run NAME` logged and analysed into $(OUT)/runs/NAME, then the paper
# tables of out/arm2, out/puma560, out/tendon. rcs-run exits 3 when the
# controller faults, as the tendon robot's CTC of alpha_1 is meant to.
RUN_SCENARIOS := arm2_sgn arm2_sat arm2_pi_sat arm2_sgn_paper_gain arm2_sat_paper_gain arm2_pi_sat_paper_gain \
                 puma560_pi_sat puma560_ctc \
                 tendon_open_loop_r0 tendon_open_loop tendon_ctc_alpha2 tendon_ctc_gamma tendon_ctc_alpha1
run: deps
	@$(MAKE) --no-print-directory all
	@for s in $(RUN_SCENARIOS); do \
	  $(BIN)/rcs-run $$s --out $(OUT)/runs/$$s; rc=$$?; [ $$rc = 0 ] || [ $$rc = 3 ] || exit $$rc; \
	done
	$(PY) host/tools/run_main.py --out $(OUT)

test: deps
	@$(MAKE) --no-print-directory all tests
	$(PY) tests/run_tests.py --build $(BUILD)

# The edit-compile-test loop: the unit tests and the closed loops over LCM.
check: deps
	@$(MAKE) --no-print-directory all tests
	$(PY) tests/run_tests.py --build $(BUILD) --check

# Hardware in the loop over a real vcan interface, in a VM where the kernel has
# no CAN (as here and in CI): tests/hil/vm.sh.
hil: deps
	@$(MAKE) --no-print-directory all $(HIL_BIN)/can_roundtrip
	@$(MAKE) --no-print-directory hil-vm-test

bench: deps
	@$(MAKE) --no-print-directory all
	$(PY) host/tools/bench.py --build $(BUILD) --out $(OUT)

clean:
	rm -rf $(BUILD) $(OUT)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
