# MAVLink 2 C headers generated at build time from the official message definitions
# shipped with pymavlink (issue 5: no hand-written CRC tables or message layouts).
#
# A fresh clone needs only network access to PyPI: pymavlink (pinned) is installed into a
# virtual environment inside the build tree, because Debian's python3 refuses system-wide
# pip installs. Set TVP_MAVLINK_PYTHON to an interpreter that already has pymavlink and
# pyserial to skip the venv (e.g. offline builds).
#
# Provides:
#   tvp_mavlink_headers        INTERFACE target: generated headers as SYSTEM includes
#   tvp_mavlink_python         target: that interpreter is ready
#   TVP_MAVLINK_PYTHON_EXE     interpreter with pymavlink + pyserial (cache, for peer tests)
include_guard(GLOBAL)

set(TVP_PYMAVLINK_VERSION 2.4.49 CACHE STRING "pymavlink version installed into the build venv")
set(TVP_PYSERIAL_VERSION 3.5 CACHE STRING "pyserial version installed into the build venv")
set(TVP_MAVLINK_PYTHON "" CACHE FILEPATH
  "Python with pymavlink+pyserial already installed; empty = create ${CMAKE_BINARY_DIR}/pyenv")

set(_tvp_mav_gen_dir ${CMAKE_BINARY_DIR}/generated/mavlink)
set(_tvp_mav_script ${PROJECT_SOURCE_DIR}/src/link/mavgen.py)

if(TVP_MAVLINK_PYTHON)
  set(TVP_MAVLINK_PYTHON_EXE ${TVP_MAVLINK_PYTHON})
  set(TVP_MAVLINK_PYTHON_STAMP ${CMAKE_BINARY_DIR}/pyenv-external.stamp)
  add_custom_command(OUTPUT ${TVP_MAVLINK_PYTHON_STAMP}
    COMMAND ${TVP_MAVLINK_PYTHON_EXE} -c "import pymavlink, serial"
    COMMAND ${CMAKE_COMMAND} -E touch ${TVP_MAVLINK_PYTHON_STAMP}
    COMMENT "Checking pymavlink in ${TVP_MAVLINK_PYTHON_EXE}")
else()
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)
  set(_tvp_venv ${CMAKE_BINARY_DIR}/pyenv)
  set(TVP_MAVLINK_PYTHON_EXE ${_tvp_venv}/bin/python3)
  set(TVP_MAVLINK_PYTHON_STAMP ${_tvp_venv}/tvp-pymavlink-${TVP_PYMAVLINK_VERSION}.stamp)
  add_custom_command(OUTPUT ${TVP_MAVLINK_PYTHON_STAMP}
    COMMAND ${Python3_EXECUTABLE} -m venv ${_tvp_venv}
    COMMAND ${TVP_MAVLINK_PYTHON_EXE} -m pip install --quiet --disable-pip-version-check
            pymavlink==${TVP_PYMAVLINK_VERSION} pyserial==${TVP_PYSERIAL_VERSION}
    COMMAND ${CMAKE_COMMAND} -E touch ${TVP_MAVLINK_PYTHON_STAMP}
    COMMENT "Installing pymavlink ${TVP_PYMAVLINK_VERSION} into ${_tvp_venv} (needs PyPI or PIP_FIND_LINKS)"
    VERBATIM)
endif()

# Visible from every directory (tests run the peer script with this interpreter).
set(TVP_MAVLINK_PYTHON_EXE ${TVP_MAVLINK_PYTHON_EXE} CACHE INTERNAL "python with pymavlink")
add_custom_target(tvp_mavlink_python DEPENDS ${TVP_MAVLINK_PYTHON_STAMP})

add_custom_command(
  OUTPUT ${_tvp_mav_gen_dir}/common/mavlink.h
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_tvp_mav_gen_dir}
  COMMAND ${TVP_MAVLINK_PYTHON_EXE} ${_tvp_mav_script} ${_tvp_mav_gen_dir}
  DEPENDS ${TVP_MAVLINK_PYTHON_STAMP} ${_tvp_mav_script}
  COMMENT "Generating MAVLink 2 C headers (common.xml) with mavgen"
  VERBATIM)
add_custom_target(tvp_mavlink_generate DEPENDS ${_tvp_mav_gen_dir}/common/mavlink.h)

add_library(tvp_mavlink_headers INTERFACE)
add_dependencies(tvp_mavlink_headers tvp_mavlink_generate)
target_include_directories(tvp_mavlink_headers SYSTEM INTERFACE ${_tvp_mav_gen_dir})
