# The firmware as a bare-metal image for QEMU's MPS2 boards (make mcu):
#   m7: -M mps2-an500, Cortex-M7 with a double-precision FPU (the target)
#   m4: -M mps2-an386, Cortex-M4F, single-precision FPU (doubles in software)
# The same core and platform-neutral sources as rcs-fw, no heap (the trap
# archive stands in for malloc and must stay unlinked), -fstack-usage and
# -fcallgraph-info=su for the static stack bound, no --help text in flash
# (FW_OPTIONS_NO_HELP). FMA contraction is off so
# the arithmetic is the x86 build's, operation for operation.
MCU_DIR        := $(BUILD)/mcu
MCU_SRCS       := $(FW_CORE_SRCS) $(FW_COMMON_SRCS) firmware/mcu/main.c firmware/mcu/startup.c \
                  firmware/mcu/semihost.c firmware/mcu/fmt.c
MCU_COMMON     := -std=c11 -O2 -MMD -MP -mthumb -ffunction-sections -fdata-sections -ffp-contract=off -fno-common \
                  -Wall -Wextra -Werror -Wno-format-truncation -DFW_NO_STRTOD -DFW_OPTIONS_NO_HELP -fstack-usage -fcallgraph-info=su \
                  -Ifirmware/core -Ifirmware/common -Ifirmware/mcu
MCU_CPU_m7     := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard
MCU_CPU_m4     := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
MCU_LDFLAGS    := -nostartfiles -T firmware/mcu/mcu.ld -Wl,--gc-sections -Wl,--no-warn-rwx-segments
MCU_LIBS       := -lm -lc -lgcc
MCU_IMAGES     := $(MCU_DIR)/m7/rcs-fw-mcu.elf $(MCU_DIR)/m4/rcs-fw-mcu.elf $(MCU_DIR)/m7/heap-probe.elf \
                  $(MCU_DIR)/m7/rcs-fw-mcu-uart.elf $(MCU_DIR)/m7/rcs-fw-mcu-eth.elf

define mcu_variant
$(MCU_DIR)/$(1)/obj/%.o: %.c
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(MCU_COMMON) $(MCU_CPU_$(1)) -c $$< -o $$@

$(MCU_DIR)/$(1)/probe/heap_probe_main.o: firmware/mcu/main.c
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(MCU_COMMON) $(MCU_CPU_$(1)) -DFW_MCU_HEAP_PROBE -c $$< -o $$@

$(MCU_DIR)/$(1)/probe/uart_main.o: firmware/mcu/main.c
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(MCU_COMMON) $(MCU_CPU_$(1)) -DFW_MCU_LINK_UART -c $$< -o $$@

$(MCU_DIR)/$(1)/probe/eth_main.o: firmware/mcu/main.c
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(MCU_COMMON) $(MCU_CPU_$(1)) -DFW_MCU_LINK_ETH -c $$< -o $$@

# The peripheral links (smoke runs): the image with the UART or the Ethernet.
$(MCU_DIR)/$(1)/rcs-fw-mcu-%.elf: $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(filter-out firmware/mcu/main.c,$(MCU_SRCS))) \
                                  $(MCU_DIR)/$(1)/obj/firmware/mcu/%.o $(MCU_DIR)/$(1)/probe/%_main.o \
                                  $(MCU_DIR)/$(1)/libheap_trap.a firmware/mcu/mcu.ld
	$(ARM_CC) $(MCU_CPU_$(1)) -mthumb $(MCU_LDFLAGS) \
	  $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(filter-out firmware/mcu/main.c,$(MCU_SRCS))) \
	  $(MCU_DIR)/$(1)/obj/firmware/mcu/$$*.o $(MCU_DIR)/$(1)/probe/$$*_main.o $(MCU_DIR)/$(1)/libheap_trap.a $(MCU_LIBS) -o $$@

$(MCU_DIR)/$(1)/libheap_trap.a: $(MCU_DIR)/$(1)/obj/firmware/mcu/heap_trap.o
	rm -f $$@ && $(ARM_AR) rcs $$@ $$^

$(MCU_DIR)/$(1)/rcs-fw-mcu.elf: $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(MCU_SRCS)) $(MCU_DIR)/$(1)/libheap_trap.a firmware/mcu/mcu.ld
	$(ARM_CC) $(MCU_CPU_$(1)) -mthumb $(MCU_LDFLAGS) -Wl,-Map=$$@.map \
	  $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(MCU_SRCS)) $(MCU_DIR)/$(1)/libheap_trap.a $(MCU_LIBS) -o $$@

$(MCU_DIR)/$(1)/heap-probe.elf: $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(filter-out firmware/mcu/main.c,$(MCU_SRCS))) \
                                $(MCU_DIR)/$(1)/probe/heap_probe_main.o $(MCU_DIR)/$(1)/libheap_trap.a firmware/mcu/mcu.ld
	$(ARM_CC) $(MCU_CPU_$(1)) -mthumb $(MCU_LDFLAGS) \
	  $(patsubst %.c,$(MCU_DIR)/$(1)/obj/%.o,$(filter-out firmware/mcu/main.c,$(MCU_SRCS))) \
	  $(MCU_DIR)/$(1)/probe/heap_probe_main.o $(MCU_DIR)/$(1)/libheap_trap.a $(MCU_LIBS) -o $$@
endef

ARM_AR ?= arm-none-eabi-ar
$(eval $(call mcu_variant,m7))
$(eval $(call mcu_variant,m4))

.PHONY: mcu
mcu: $(MCU_IMAGES)

# The budgets table of docs/mcu.md: the three robots on the M7 and the M4F.
.PHONY: mcu-budgets
mcu-budgets: deps
	@$(MAKE) --no-print-directory all mcu
	$(PY) host/tools/mcu_budgets.py --build $(BUILD) --json $(BUILD)/mcu/budgets.json

TEST_BINS += $(MCU_IMAGES)
# the peripheral links' objects are made through a pattern rule: keep them
.SECONDARY: $(foreach v,m7 m4,$(foreach l,uart eth,$(MCU_DIR)/$(v)/obj/firmware/mcu/$(l).o $(MCU_DIR)/$(v)/probe/$(l)_main.o))
