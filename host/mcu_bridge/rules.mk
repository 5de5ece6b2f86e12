# rcs-mcu: the host side of the firmware image (firmware/mcu), between QEMU's
# semihosting link and the simulator's LCM channels.
MCU_BRIDGE_OBJS := $(OBJ)/host/mcu_bridge/rcs_mcu.o $(filter-out $(FW_APP_MAIN_OBJS),$(FW_APP_OBJS)) $(FW_COMMON_OBJS)

$(OBJ)/host/mcu_bridge/%.o: host/mcu_bridge/%.c | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(FW_INC) $(LCM_CFLAGS) -c $< -o $@

$(BIN)/rcs-mcu: $(MCU_BRIDGE_OBJS) $(LIB_FW_CORE) $(LIB_LCMTYPES)
	@mkdir -p $(dir $@)
	$(CC) $(MCU_BRIDGE_OBJS) $(LIB_FW_CORE) $(LIB_LCMTYPES) $(LCM_LIBS) -lm $(LDFLAGS) -o $@

ALL_TARGETS += $(BIN)/rcs-mcu
