# Hardware-in-the-loop VM harness. Included from the top Makefile:
#   include tests/hil/rules.mk
# `make hil-vm-smoke` builds can_roundtrip (dynamically linked, so the VM's
# copy-with-shared-libraries path is exercised too) and runs 10,000 classic and
# 10,000 CAN FD round trips on vcan0 inside the VM. The VM cache (kernel,
# busybox, base initramfs) lives in $(BUILD)/hil/.
HIL_DIR   := tests/hil
HIL_BIN   := $(BUILD)/hil/bin
HIL_CACHE ?= $(abspath $(BUILD))/hil
HIL_VM    := HIL_CACHE=$(HIL_CACHE) $(HIL_DIR)/vm.sh
HIL_TIMEOUT ?= 150

$(HIL_BIN)/can_roundtrip: $(HIL_DIR)/can_roundtrip.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< $(LDFLAGS)

.PHONY: hil-vm-prepare hil-vm-smoke hil-vm-test
hil-vm-prepare:
	$(HIL_VM) prepare

hil-vm-smoke: $(HIL_BIN)/can_roundtrip
	$(HIL_VM) run --payload $(HIL_DIR)/smoke_payload.sh --bin $(HIL_BIN)/can_roundtrip --timeout $(HIL_TIMEOUT)

# The pytest checks of the harness (markers, exit codes, loud failures).
hil-vm-test: $(HIL_BIN)/can_roundtrip
	RCS_BUILD=$(abspath $(BUILD)) HIL_CACHE=$(HIL_CACHE) $(PY) -m pytest -q -p no:cacheprovider $(HIL_DIR)/test_vm_smoke.py

# `make test` runs the harness's pytest checks too (tests/run_tests.py), so the
# VM's boot and vcan0 are checked on every CI run.
TEST_BINS += $(HIL_BIN)/can_roundtrip

# can_inject: bad frames against a running rcs-fw over CAN,
# built on the firmware core's codec.
$(HIL_BIN)/can_inject: $(HIL_DIR)/can_inject.c $(LIB_FW_CORE)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Ifirmware/core -o $@ $< $(LIB_FW_CORE) -lm $(LDFLAGS)

TEST_BINS += $(HIL_BIN)/can_inject
# (tests: $(TEST_BINS) in tests/rules.mk is read before this file.)
tests: $(HIL_BIN)/can_inject $(BIN)/rcs-logger
