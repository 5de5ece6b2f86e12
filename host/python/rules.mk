# `make py`: the rcs Python package (host/python) built into a wheel and
# installed into the venv build/venv (the one `make bench` fills with the
# peers, host/bench/bench.mk). Cheap to repeat: the build deps are pinned in
# host/python/requirements.txt and installed once (no build isolation), the
# extension links the build's own librcs_host.a, the CMake build folder stays in build/python/cmake and compiles through ccache
# when it is installed, and the wheel is rebuilt only when its sources change.
PY_DIR     := $(BUILD)/python
PY_VENV    := $(BUILD)/venv
PY_VPY     := $(PY_VENV)/bin/python
PY_REQ     := host/python/requirements.txt
PY_REQ_STAMP := $(PY_VENV)/.rcs-requirements
PY_STAMP   := $(PY_VENV)/.rcs-installed
PY_SOURCES := $(wildcard host/python/pyproject.toml host/python/CMakeLists.txt host/python/src/*.cpp host/python/src/*.hpp host/python/rcs/*.py) \
              $(wildcard host/src/*.cpp host/include/rcs/*.hpp host/robots/*.robot lcmtypes/*.lcm)
PY_CCACHE  := $(if $(shell command -v ccache 2>/dev/null),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

$(PY_REQ_STAMP): $(PY_REQ)
	@mkdir -p $(PY_DIR)
	@echo "py: installing $(PY_REQ) into $(PY_VENV); log $(PY_DIR)/venv.log"
	@rm -f $@; [ -x $(PY_VPY) ] || /usr/bin/python3 -m venv $(PY_VENV) > $(PY_DIR)/venv.log 2>&1 || \
	  { echo "py: '/usr/bin/python3 -m venv $(PY_VENV)' failed:"; tail -n 3 $(PY_DIR)/venv.log; exit 1; }
	@$(PY_VENV)/bin/pip install --disable-pip-version-check --retries 2 --timeout 15 -q -r $(PY_REQ) >> $(PY_DIR)/venv.log 2>&1 || \
	  { echo "py: 'pip install -r $(PY_REQ)' failed:"; tail -n 5 $(PY_DIR)/venv.log; exit 1; }
	@touch $@

$(PY_STAMP): $(PY_REQ_STAMP) $(PY_SOURCES) $(HOST_LIB)
	@echo "py: building the rcs wheel (host/python) into $(PY_DIR)/dist; log $(PY_DIR)/wheel.log"
	@rm -f $@ $(PY_DIR)/dist/rcs-*.whl; \
	if ! CMAKE_ARGS="$(PY_CCACHE) -DRCS_HOST_LIB=$(abspath $(HOST_LIB))" CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PY_VENV)/bin/pip wheel --disable-pip-version-check \
	    --no-build-isolation --no-deps -w $(PY_DIR)/dist --config-settings=build-dir=$(abspath $(PY_DIR))/cmake \
	    ./host/python > $(PY_DIR)/wheel.log 2>&1; then \
	  echo "py: building the wheel failed:"; grep -m 5 -E "error|Error" $(PY_DIR)/wheel.log; exit 1; fi
	@$(PY_VENV)/bin/pip install --disable-pip-version-check --no-deps --force-reinstall -q $(PY_DIR)/dist/rcs-*.whl \
	  >> $(PY_DIR)/wheel.log 2>&1 || { echo "py: installing the wheel failed"; tail -n 5 $(PY_DIR)/wheel.log; exit 1; }
	@touch $@

.PHONY: py
py: $(PY_STAMP)
tests: $(PY_STAMP)
