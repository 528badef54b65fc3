# Copyright 2026 swarm_clf developers
# SPDX-License-Identifier: Apache-2.0
#
# The ROS 2 Jazzy wheels on PyPI export *__rosidl_generator_py* CMake targets whose
# INTERFACE_INCLUDE_DIRECTORIES name the wheel build machine's Python and NumPy include
# folders (/opt/python/cp311-cp311/...). CMake refuses to generate with "Imported target
# ... includes non-existent path". This module defers, to the end of the top-level
# directory, a function that replaces every such entry with this interpreter's Python3
# and NumPy include folders. On a normal ROS install no entry matches, so it does nothing.

function(swarm_fix_wheel_python_includes)
  get_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
  set(_python_includes "")
  foreach(_target IN LISTS _targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    list(FILTER _dirs EXCLUDE REGEX "^/opt/python/")
    get_target_property(_orig ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs STREQUAL _orig)
      continue()
    endif()
    if(NOT _python_includes)
      find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
      set(_python_includes ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    endif()
    list(APPEND _dirs ${_python_includes})
    list(REMOVE_DUPLICATES _dirs)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dirs}")
    message(STATUS "swarm_interfaces: repaired wheel include paths of ${_target}")
  endforeach()
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL swarm_fix_wheel_python_includes)
