# Fuzzing and the sanitizer build.
#
# libFuzzer targets (tests/fuzz/fuzz_*.c[pp], what each exercises and asserts
# in its header) built with clang-14 + ASan + UBSan into $(BUILD)/fuzz/, from
# their own objects of the sources under test (the gcc objects are not
# instrumented). Seeds: tests/fuzz/corpus/<target>/ (regenerate with
# `make fuzz-seeds`); new inputs and crash artifacts stay in $(BUILD)/fuzz/.
#   make fuzz        each target for FUZZ_SECONDS (60 s)
#   make fuzz-ci     each target for 30 s (tests/run_tests.py runs the same)
#   make asan        the gtest suite built with ASan + UBSan into $(ASAN_BUILD), run
FUZZ_CC      ?= clang-14
FUZZ_CXX     ?= clang++-14
FUZZ_SECONDS ?= 60
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_OBJ     := $(FUZZ_DIR)/obj
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_DEFS    := -DRCS_ROOT='"$(CURDIR)"'
FUZZ_CFLAGS   = -std=c11 -O1 -g $(WARN) -D_POSIX_C_SOURCE=200809L $(FUZZ_SAN) -fsanitize=fuzzer-no-link \
                $(FUZZ_DEFS) $(FW_INC) $(LCM_CFLAGS)
FUZZ_CXXFLAGS = -std=c++17 -O1 -g $(WARN) $(FUZZ_SAN) -fsanitize=fuzzer-no-link $(FUZZ_DEFS) \
                -I/usr/include/eigen3 $(HOST_INC) -Iidentification/include $(FW_INC)

# The C++ LCM log reader (identification/) is fuzzed when it is there.
FUZZ_LOG_SRC := $(wildcard identification/src/lcm_log.cpp)
FUZZ_TARGETS := fuzz_lcm_state fuzz_can_rx fuzz_param_file fuzz_fw_setup fuzz_robot_file $(if $(FUZZ_LOG_SRC),fuzz_lcm_log)
FUZZ_BINS    := $(addprefix $(FUZZ_DIR)/,$(FUZZ_TARGETS))

FUZZ_FW_CORE := $(patsubst %.c,$(FUZZ_OBJ)/%.c.o,$(FW_CORE_SRCS))
FUZZ_FW_INIT := $(patsubst %.c,$(FUZZ_OBJ)/%.c.o,$(FW_COMMON_SRCS)) $(FUZZ_OBJ)/firmware/app/param_load.c.o
FUZZ_HOST    := $(patsubst %.cpp,$(FUZZ_OBJ)/%.cpp.o,$(wildcard host/src/*.cpp))

$(FUZZ_OBJ)/%.c.o: %.c | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -MMD -MP -c $< -o $@

$(FUZZ_OBJ)/%.cpp.o: %.cpp
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS) -MMD -MP -c $< -o $@

# Generated code: LCM's own flags (see lcmtypes/rules.mk).
$(FUZZ_OBJ)/gen/%.c.o: $(GEN)/c/%.c $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) -std=c11 -O1 -g -w -fno-strict-aliasing $(FUZZ_SAN) -fsanitize=fuzzer-no-link $(LCM_CFLAGS) -c $< -o $@

$(FUZZ_DIR)/fuzz_lcm_state: $(FUZZ_OBJ)/tests/fuzz/fuzz_lcm_state.c.o $(FUZZ_OBJ)/firmware/app/lcm_decode.c.o \
                            $(FUZZ_OBJ)/gen/rcs_arm_state_t.c.o $(FUZZ_FW_INIT) $(FUZZ_FW_CORE)
$(FUZZ_DIR)/fuzz_can_rx: $(FUZZ_OBJ)/tests/fuzz/fuzz_can_rx.cpp.o $(FUZZ_OBJ)/host/src/dbc.cpp.o $(FUZZ_FW_CORE)
$(FUZZ_DIR)/fuzz_param_file: $(FUZZ_OBJ)/tests/fuzz/fuzz_param_file.c.o $(FUZZ_FW_INIT) $(FUZZ_FW_CORE)
$(FUZZ_DIR)/fuzz_fw_setup: $(FUZZ_OBJ)/tests/fuzz/fuzz_fw_setup.c.o $(FUZZ_FW_INIT) $(FUZZ_FW_CORE)
$(FUZZ_DIR)/fuzz_robot_file: $(FUZZ_OBJ)/tests/fuzz/fuzz_robot_file.cpp.o $(FUZZ_HOST)
$(FUZZ_DIR)/fuzz_lcm_log: $(FUZZ_OBJ)/tests/fuzz/fuzz_lcm_log.cpp.o $(FUZZ_OBJ)/identification/src/lcm_log.cpp.o

$(FUZZ_BINS):
	@mkdir -p $(dir $@)
	$(FUZZ_CXX) $(FUZZ_SAN) -fsanitize=fuzzer $^ $(LCM_LIBS) $(HOST_LDLIBS) -o $@

# Seeds: encoded messages and frames from the generated types and the codec,
# the repo's robot files, a small log (tests/fuzz/make_seeds.c).
$(FUZZ_DIR)/make_seeds: tests/fuzz/make_seeds.c $(LIB_FW_CORE) $(OBJ)/gen/rcs_arm_state_t.o | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(FW_INC) $(LCM_CFLAGS) -DRCS_ROOT='"$(CURDIR)"' $< $(LIB_FW_CORE) $(OBJ)/gen/rcs_arm_state_t.o $(LCM_LIBS) -lm -o $@

.PHONY: fuzz-build fuzz-seeds asan asan-build
fuzz-build: $(FUZZ_BINS)

fuzz-seeds: $(FUZZ_DIR)/make_seeds
	$(FUZZ_DIR)/make_seeds tests/fuzz/corpus

# tests/run_tests.py builds (make fuzz-build / asan-build) and runs these
# stages; the same stages run at the end of `make test`.
fuzz: deps
	$(PY) tests/run_tests.py --build $(BUILD) --stages fuzz --fuzz-seconds $(FUZZ_SECONDS)

fuzz-ci: deps
	$(PY) tests/run_tests.py --build $(BUILD) --stages fuzz --fuzz-seconds 30

# Sanitizer build of the gtest suite (plus rcs-fw and rcs-sim for the pytest
# tests). The flags go into CC/CXX, not EXTRA_*FLAGS, because the firmware
# tests' link lines (tests/unit/fw.mk) do not pass LDFLAGS. gcc's
# -fsanitize=undefined leaves out float-cast-overflow: added, a double out of
# an integer's range is where bad numbers bite.
ASAN_BUILD ?= build-asan
ASAN_FLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=all
ASAN_BINS   = $(filter $(BIN)/test_%,$(TEST_BINS)) $(BIN)/rcs-fw $(HOST_SIM)

.PHONY: asan-bins
asan-bins: $(ASAN_BINS)

asan-build:
	@$(MAKE) --no-print-directory BUILD=$(ASAN_BUILD) OPT='-O1 -g' HOST_OPT= FW_OPT= \
	  CC='$(CC) $(ASAN_FLAGS)' CXX='$(CXX) $(ASAN_FLAGS)' asan-bins

asan: deps
	$(PY) tests/run_tests.py --build $(BUILD) --stages asan --asan-build $(ASAN_BUILD)

