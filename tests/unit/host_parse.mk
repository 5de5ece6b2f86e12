# Unit tests of the host tools' command-line number parser (rcs/parse_number.hpp).
TEST_HOST_PARSE := $(BIN)/test_host_parse

$(OBJ)/tests/unit/test_host_parse.o: tests/unit/test_host_parse.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Ihost/include -c $< -o $@

$(TEST_HOST_PARSE): $(OBJ)/tests/unit/test_host_parse.o
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_HOST_PARSE)
