# Firmware: core (freestanding, allocation-free) and the POSIX app around it.
FW_CORE_SRCS := $(wildcard firmware/core/*.c)
FW_APP_SRCS  := $(wildcard firmware/app/*.c)
# Platform-neutral code shared by rcs-fw and the microcontroller image: the
# parameter-file parser, the robot loader, the configuration from options.
FW_COMMON_SRCS := $(wildcard firmware/common/*.c)
FW_COMMON_OBJS := $(patsubst %.c,$(OBJ)/%.o,$(FW_COMMON_SRCS))
FW_CORE_OBJS := $(patsubst %.c,$(OBJ)/%.o,$(FW_CORE_SRCS))
FW_APP_OBJS  := $(patsubst %.c,$(OBJ)/%.o,$(FW_APP_SRCS))
# rcs-fw's own parts (fw_app.h; all but main and usage also in rcs-batch,
# host/batch/rules.mk); the rest of firmware/app is shared with rcs-mcu.
FW_APP_MAIN_OBJS := $(patsubst %,$(OBJ)/firmware/app/%.o,main args loops telemetry rt usage)
FW_INC       := -Ifirmware/core -Ifirmware/common -Ifirmware/app
LIB_FW_CORE  := $(LIB)/librcs_fw_core.a

# The same core sources for a Cortex-M4F: freestanding, no builtins, so any
# libc call other than math/string shows up as an undefined symbol.
ARM_CC     ?= arm-none-eabi-gcc
ARM_CFLAGS := -std=c11 -O2 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
              -ffreestanding -fno-builtin -Wall -Wextra -Werror -Ifirmware/core
FW_ARM_OBJS := $(patsubst %.c,$(OBJ)/arm/%.o,$(FW_CORE_SRCS))

# FW_OPT: rcs-fw and rcs-batch's firmware at -O3. GCC 12 at -O2 leaves the
# RNE's 3-vector helpers out of line (one Puma RNE pass 0.83 -> 0.51 us); with
# the simulator's objects at HOST_OPT too, the Puma in batch went from 97.7x to
# 100.1x (rcs-batch --time, median of 15). Without -ffast-math and with -std=c11
# (no contraction) the arithmetic is the same: every per-tick message of the
# logs is the same byte for byte as at -O2. The microcontroller images keep
# their own flags (firmware/mcu).
FW_OPT ?= -O3
$(OBJ)/firmware/core/%.o: firmware/core/%.c firmware/rules.mk
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(FW_OPT) -fPIC $(FW_INC) -c $< -o $@

$(OBJ)/firmware/common/%.o: firmware/common/%.c firmware/rules.mk
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(FW_OPT) -fPIC $(FW_INC) -c $< -o $@

$(OBJ)/firmware/app/%.o: firmware/app/%.c firmware/rules.mk | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(FW_OPT) $(FW_INC) $(LCM_CFLAGS) -c $< -o $@

$(OBJ)/arm/firmware/core/%.o: firmware/core/%.c
	@mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@

$(LIB_FW_CORE): $(FW_CORE_OBJS)
	@mkdir -p $(dir $@)
	ar rcs $@ $^

# -rdynamic exports rcs_fw_steady/rcs_fw_tick for the LD_PRELOAD heap probe.
$(BIN)/rcs-fw: $(FW_APP_OBJS) $(FW_COMMON_OBJS) $(LIB_FW_CORE) $(LIB_LCMTYPES)
	@mkdir -p $(dir $@)
	$(CC) -rdynamic $(FW_APP_OBJS) $(FW_COMMON_OBJS) $(LIB_FW_CORE) $(LIB_LCMTYPES) $(LCM_LIBS) -lm $(LDFLAGS) -o $@

.PHONY: firmware-arm
firmware-arm: $(FW_ARM_OBJS)

ALL_TARGETS += $(LIB_FW_CORE) $(BIN)/rcs-fw
