# `make bench` for the Puma 560 dynamics: our host library and firmware RNE
# (bench_rcs), Pinocchio's C++ API (bench_pinocchio) and roboticstoolbox-python
# (host/bench/bench_rtb.py), all measured in the same run by host/tools/bench.py.
#
# The peers come from PyPI into the venv $(BUILD)/venv (pinned in
# host/bench/requirements.txt). A peer that cannot be installed or built never
# stops the bench: the failure goes to a log in $(BUILD)/bench/ and bench.py
# names the missing peer and why.
#
# Our code and Pinocchio are compiled with the same flags (-O3 -DNDEBUG, g++):
# bench_rcs links its own -O3 copies of the host library and firmware sources
# (the project's default build is -O2 -g with Eigen's assertions on).
BENCH_DIR   := $(BUILD)/bench
BENCH_VENV  := $(BUILD)/venv
BENCH_VPY   := $(BENCH_VENV)/bin/python
BENCH_REQ   := host/bench/requirements.txt
BENCH_STAMP := $(BENCH_VENV)/.requirements-installed
BENCH_RCS   := $(BIN)/bench_rcs
BENCH_PIN   := $(BIN)/bench_pinocchio
BENCH_OPT   := -O3 -DNDEBUG

# The -O3 copies of the library sources warn but do not stop on warnings: the
# default build already holds them to -Werror, and -O3 adds false positives
# (-Wmaybe-uninitialized); bench_rcs.cpp itself is built with -Werror.
BENCH_CXXFLAGS := -std=c++17 $(BENCH_OPT) -Wall -Wextra -Wno-maybe-uninitialized -MMD -MP -isystem /usr/include/eigen3 $(EXTRA_CXXFLAGS)
BENCH_CFLAGS   := -std=c11 $(BENCH_OPT) -Wall -Wextra -Wno-maybe-uninitialized -MMD -MP -D_POSIX_C_SOURCE=200809L $(EXTRA_CFLAGS)

BENCH_HOST_OBJS := $(patsubst host/src/%.cpp,$(OBJ)/bench/host/src/%.o,$(wildcard host/src/*.cpp))
BENCH_FW_OBJS   := $(patsubst %.c,$(OBJ)/bench/%.o,$(wildcard firmware/core/*.c) $(FW_COMMON_SRCS) firmware/app/param_load.c)

$(OBJ)/bench/host/%.o: host/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(BENCH_CXXFLAGS) $(HOST_INC) -c $< -o $@

$(OBJ)/bench/firmware/%.o: firmware/%.c
	@mkdir -p $(dir $@)
	$(CC) $(BENCH_CFLAGS) $(FW_INC) -c $< -o $@

$(BENCH_RCS): $(OBJ)/bench/host/bench/bench_rcs.o $(BENCH_HOST_OBJS) $(BENCH_FW_OBJS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ -lbenchmark -pthread $(HOST_LDLIBS) -o $@

$(OBJ)/bench/host/bench/bench_rcs.o: host/bench/bench_rcs.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(BENCH_CXXFLAGS) -Werror $(HOST_INC) $(FW_INC) -c $< -o $@

# The venv: Debian's python3 (python3-venv), then the pinned requirements; if
# the whole set cannot be installed, each peer on its own, so one missing
# peer does not take the other with it. The stamp exists only when all went in.
$(BENCH_STAMP): $(BENCH_REQ)
	@mkdir -p $(BENCH_DIR)
	@echo "bench: installing the peers into $(BENCH_VENV) (pip, $(BENCH_REQ)); log $(BENCH_DIR)/venv.log"
	@rm -f $@; : > $(BENCH_DIR)/venv.log; \
	if ! [ -x $(BENCH_VPY) ] && ! /usr/bin/python3 -m venv $(BENCH_VENV) >> $(BENCH_DIR)/venv.log 2>&1; then \
	  echo "bench: WARNING: '/usr/bin/python3 -m venv $(BENCH_VENV)' failed; the Python peers will be reported missing"; \
	  tail -n 3 $(BENCH_DIR)/venv.log; \
	elif $(BENCH_VENV)/bin/pip install --disable-pip-version-check --retries 2 --timeout 15 -q -r $(BENCH_REQ) >> $(BENCH_DIR)/venv.log 2>&1; then \
	  touch $@; \
	else \
	  echo "bench: WARNING: 'pip install -r $(BENCH_REQ)' failed (see $(BENCH_DIR)/venv.log); trying each peer alone"; \
	  for p in pin roboticstoolbox-python; do \
	    spec=$$(grep -E "^$$p==" $(BENCH_REQ)); \
	    $(BENCH_VENV)/bin/pip install --disable-pip-version-check --retries 2 --timeout 15 -q "$$spec" >> $(BENCH_DIR)/venv.log 2>&1 \
	      || echo "bench: WARNING: 'pip install $$spec' failed"; \
	  done; \
	fi

# Pinocchio from the `pin` wheel's cmeel.prefix. The defines are those of its
# CMake targets pinocchio_headers and pinocchio_default (Pinocchio 4's
# 25-type joint variant needs the raised Boost.MPL limits; the explicit
# template instantiations in libpinocchio_default halve the compile time and
# time the same). On failure the log says why and no binary is left.
BENCH_PIN_DEFS := -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
                  -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12

$(BENCH_PIN): host/bench/bench_pinocchio.cpp $(OBJ)/bench/host/src/robot_file.o $(BENCH_STAMP)
	@mkdir -p $(dir $@) $(BENCH_DIR)
	@rm -f $@; log=$(BENCH_DIR)/bench_pinocchio.log; : > $$log; \
	prefix=$$($(BENCH_VPY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' 2>>$$log)/cmeel.prefix; \
	if ! [ -f $$prefix/include/pinocchio/multibody.hpp ]; then \
	  echo "Pinocchio headers not found in $$prefix (the pin wheel is not installed: see $(BENCH_DIR)/venv.log)" >> $$log; \
	  echo "bench: WARNING: $$(tail -n 1 $$log)"; \
	else \
	  echo "bench: compiling $@ against $$prefix (about 1.5 min)"; \
	  if $(CXX) $(BENCH_OPT) -std=c++17 $(BENCH_PIN_DEFS) $(HOST_INC) -isystem $$prefix/include -isystem /usr/include/eigen3 \
	       -MMD -MP -MT $@ -MF $(OBJ)/bench/bench_pinocchio.d \
	       -c host/bench/bench_pinocchio.cpp -o $(OBJ)/bench/bench_pinocchio.o >> $$log 2>&1 && \
	     $(CXX) $(LDFLAGS) $(OBJ)/bench/bench_pinocchio.o $(OBJ)/bench/host/src/robot_file.o -L$$prefix/lib \
	       -lpinocchio_default -Wl,-rpath,$$prefix/lib -lbenchmark -pthread -o $@ >> $$log 2>&1; then \
	    echo "built with: $(CXX) $(BENCH_OPT) -std=c++17 $(BENCH_PIN_DEFS) -isystem $$prefix/include -isystem /usr/include/eigen3 ... -lpinocchio_default" >> $$log; \
	  else \
	    rm -f $@; echo "bench: WARNING: building $@ failed, see $$log"; grep -m 3 error $$log; \
	  fi; \
	fi

.PHONY: bench-puma-build bench-puma
# Our binary must build (a failure stops the bench); the peers may be missing.
# Two jobs: the long Pinocchio compile overlaps ours (the machines have 2 cores).
bench-puma-build: deps
	@$(MAKE) --no-print-directory -j2 $(BENCH_RCS) $(BENCH_PIN)
	@$(MAKE) --no-print-directory $(PY_STAMP)

# The Puma part alone: `make -f Makefile -f host/bench/bench.mk bench-puma`.
bench-puma: bench-puma-build
	$(PY) host/tools/bench.py --build $(BUILD) --out $(OUT) --only puma560

bench: bench-puma-build

# The CAN codec's cost, now against its bit-by-bit base, with the check that
# both give the same frames: host/bench/can_codec.py, table in docs/can-codec.md.
# Its own tools come through `deps` with this package list.
BENCH_CAN_PKGS := gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm valgrind
.PHONY: bench-can
bench-can:
	@$(MAKE) --no-print-directory deps DEB_PKGS="$(BENCH_CAN_PKGS)"
	$(PY) host/bench/can_codec.py --build $(BUILD) --doc docs/can-codec.md

# The lockstep loop's ratio to real time over LCM and in batch, arm2 and Puma
# (host/tools/bench_lockstep.py; the first part of `make bench`).
.PHONY: bench-lockstep
bench-lockstep: deps
	@$(MAKE) --no-print-directory all
	$(PY) host/tools/bench_lockstep.py --build $(BUILD) --out $(OUT)
