# Firmware core and init-time loaders under gtest; the heap probe for the
# zero-allocation test of the running app.
FW_INIT_OBJS := $(FW_COMMON_OBJS) $(OBJ)/firmware/app/param_load.o

$(OBJ)/tests/unit/%.o: tests/unit/%.cpp | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -DRCS_ROOT=\"$(CURDIR)\" $(FW_INC) -Ihost/include -I$(GEN)/cpp -c $< -o $@

$(BIN)/test_fw_core: $(OBJ)/tests/unit/test_fw_core.o $(FW_INIT_OBJS) $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

$(LIB)/heap_probe.so: tests/unit/heap_probe.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -Wall -Wextra -Werror -fPIC -shared -D_GNU_SOURCE $< -ldl -o $@

$(BIN)/heap_probe_selftest: tests/unit/heap_probe_selftest.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O0 -Wall -Wextra -Werror -rdynamic $< -o $@

TEST_BINS += $(BIN)/test_fw_core $(LIB)/heap_probe.so $(BIN)/heap_probe_selftest firmware-arm

$(BIN)/test_params_agree: $(OBJ)/tests/unit/test_params_agree.o $(FW_INIT_OBJS) $(LIB_FW_CORE) $(LIB)/librcs_host.a
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) $(HOST_LDLIBS) -o $@

TEST_BINS += $(BIN)/test_params_agree

$(BIN)/test_fw_serial: $(OBJ)/tests/unit/test_fw_serial.o $(FW_INIT_OBJS) $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_serial

$(BIN)/test_rne_agree: $(OBJ)/tests/unit/test_rne_agree.o $(FW_INIT_OBJS) $(LIB_FW_CORE) $(LIB)/librcs_host.a
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) $(HOST_LDLIBS) -o $@

TEST_BINS += $(BIN)/test_rne_agree

$(BIN)/test_fw_tension: $(OBJ)/tests/unit/test_fw_tension.o $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_tension

$(BIN)/test_fw_xjoint: $(OBJ)/tests/unit/test_fw_xjoint.o $(FW_INIT_OBJS) $(LIB_FW_CORE) $(LIB)/librcs_host.a
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) $(HOST_LDLIBS) -o $@

TEST_BINS += $(BIN)/test_fw_xjoint

$(BIN)/test_fw_can: $(OBJ)/tests/unit/test_fw_can.o $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_can

$(BIN)/test_dbc_agree: $(OBJ)/tests/unit/test_dbc_agree.o $(LIB_FW_CORE) $(LIB)/librcs_host.a
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) $(HOST_LDLIBS) -o $@

TEST_BINS += $(BIN)/test_dbc_agree
