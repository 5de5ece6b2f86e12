# The rcs Python package: the C++ serial-link, two-link and tendon models of
# host/src compiled into one nanobind extension (rcs._core), the robot files of
# host/robots and the LCM types of lcmtypes (lcm-gen --python) installed with
# it, so the wheel carries the same parameters and message types as the C++
# tools (copied at build time, never kept twice in the repository).
cmake_minimum_required(VERSION 3.18)
project(rcs LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

get_filename_component(RCS_REPO "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)
find_package(Eigen3 3.3 NO_MODULE)
if(NOT Eigen3_FOUND)
  find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 /usr/local/include/eigen3 REQUIRED)
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${EIGEN3_INCLUDE_DIR}")
endif()

# The host library: the repository build's librcs_host.a (compiled -fPIC,
# host/rules.mk) when RCS_HOST_LIB names it (make py), otherwise the sources
# the bindings reach (not the CAN DBC reader) compiled here (a plain
# `pip install ./host/python`).
set(RCS_HOST_LIB "" CACHE FILEPATH "a position-independent librcs_host.a to link instead of compiling host/src")
if(RCS_HOST_LIB)
  if(NOT EXISTS "${RCS_HOST_LIB}")
    message(FATAL_ERROR "RCS_HOST_LIB=${RCS_HOST_LIB}: no such file (run make in the repository first)")
  endif()
  nanobind_add_module(_core NB_STATIC src/core.cpp)
  target_link_libraries(_core PRIVATE "${RCS_HOST_LIB}")
else()
  set(RCS_HOST_SOURCES robot_file serial_link spatial kinematics dynamics trajectory arm2 tendon vec_math)
  list(TRANSFORM RCS_HOST_SOURCES PREPEND "${RCS_REPO}/host/src/")
  list(TRANSFORM RCS_HOST_SOURCES APPEND ".cpp")
  nanobind_add_module(_core NB_STATIC src/core.cpp ${RCS_HOST_SOURCES})
endif()
target_include_directories(_core PRIVATE "${RCS_REPO}/host/include")
target_link_libraries(_core PRIVATE Eigen3::Eigen)
# glibc's vector math on x86-64 (host/src/vec_math.cpp).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_libraries(_core PRIVATE mvec m)
endif()
target_compile_options(_core PRIVATE -Wno-maybe-uninitialized)
install(TARGETS _core LIBRARY DESTINATION rcs)

# Type stubs of the extension, from its docstrings and signatures.
nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_core.pyi" DESTINATION rcs)

file(GLOB RCS_ROBOT_FILES "${RCS_REPO}/host/robots/*.robot")
install(FILES ${RCS_ROBOT_FILES} DESTINATION rcs/robots)

# The message types for rcs.log: generated from lcmtypes/*.lcm into rcs.msg.
file(GLOB RCS_LCM_TYPES "${RCS_REPO}/lcmtypes/*.lcm")
find_program(LCM_GEN lcm-gen REQUIRED)
set(RCS_MSG_DIR "${CMAKE_CURRENT_BINARY_DIR}/msg")
add_custom_command(
  OUTPUT "${RCS_MSG_DIR}/rcs/__init__.py"
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${RCS_MSG_DIR}"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${RCS_MSG_DIR}"
  COMMAND ${LCM_GEN} -p --ppath "${RCS_MSG_DIR}" ${RCS_LCM_TYPES}
  DEPENDS ${RCS_LCM_TYPES}
  COMMENT "lcm-gen --python of lcmtypes/*.lcm")
add_custom_target(rcs_msg ALL DEPENDS "${RCS_MSG_DIR}/rcs/__init__.py")
install(DIRECTORY "${RCS_MSG_DIR}/rcs/" DESTINATION rcs/msg)
# The declarations too: rcs.log reads field types and array sizes from them (JSON Schema).
install(FILES ${RCS_LCM_TYPES} DESTINATION rcs/msg)
