# Repairs imported targets exported by the ROS 2 PyPI wheels.
#
# The wheels are built in a manylinux container whose Python lives under
# /opt/python/cp311-cp311; their `<pkg>__rosidl_generator_py` targets export
# INTERFACE_INCLUDE_DIRECTORIES pointing there (Python.h and numpy headers).
# On any other machine those folders do not exist and CMake refuses to
# generate. This function replaces each include directory that does not exist
# and lies under /opt/python/ with the matching directory of the Python that
# runs this build. Existing paths are never touched, so on a regular ROS
# install (/opt/ros/jazzy) this is a no-op.

function(velcro_fix_wheel_include_dirs)
  get_directory_property(_targets IMPORTED_TARGETS)
  set(_need_fix FALSE)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      foreach(_d IN LISTS _dirs)
        if(_d MATCHES "^/opt/python/" AND NOT EXISTS "${_d}")
          set(_need_fix TRUE)
        endif()
      endforeach()
    endif()
  endforeach()
  if(NOT _need_fix)
    return()
  endif()

  find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  set(_fixed 0)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_new "")
    set(_changed FALSE)
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^/opt/python/" AND NOT EXISTS "${_d}")
        set(_changed TRUE)
        if(_d MATCHES "numpy")
          list(APPEND _new ${Python3_NumPy_INCLUDE_DIRS})
        else()
          list(APPEND _new ${Python3_INCLUDE_DIRS})
        endif()
      else()
        list(APPEND _new "${_d}")
      endif()
    endforeach()
    if(_changed)
      list(REMOVE_DUPLICATES _new)
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new}")
      math(EXPR _fixed "${_fixed} + 1")
    endif()
  endforeach()
  message(STATUS "velcro_msgs: repointed the include directories of ${_fixed} "
    "imported targets from /opt/python/... to ${Python3_INCLUDE_DIRS}")
endfunction()
