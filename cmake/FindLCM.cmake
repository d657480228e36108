# FindLCM: locate LCM (Lightweight Communications and Marshalling) and lcm-gen.
#
# Newer LCM releases ship lcmConfig.cmake (target lcm::lcm); it is preferred when present.
# Debian 12's LCM 1.3.1 ships neither a CMake package nor a usable pkg-config file (lcm.pc needs
# glib's), so we fall back to find_path/find_library and define the imported target LCM::lcm.
# Result variables: LCM_FOUND, LCM_INCLUDE_DIR, LCM_LIBRARY, LCM_GEN_EXECUTABLE.
# Helper: asapp_lcm_gen_cpp(OUT_DIR_VAR TYPES file.lcm ...) runs lcm-gen --cpp at build time.

if(NOT TARGET LCM::lcm)
  find_package(lcm CONFIG QUIET)
  if(lcm_FOUND AND TARGET lcm::lcm)
    add_library(LCM::lcm INTERFACE IMPORTED)
    set_target_properties(LCM::lcm PROPERTIES INTERFACE_LINK_LIBRARIES lcm::lcm)
  endif()
endif()

find_path(LCM_INCLUDE_DIR NAMES lcm/lcm-cpp.hpp)
find_library(LCM_LIBRARY NAMES lcm)
find_program(LCM_GEN_EXECUTABLE NAMES lcm-gen)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LCM
  REQUIRED_VARS LCM_LIBRARY LCM_INCLUDE_DIR LCM_GEN_EXECUTABLE
  REASON_FAILURE_MESSAGE "install Debian's liblcm-dev and liblcm-bin, or configure with -DASAPP_WITH_LCM=OFF")

if(LCM_FOUND AND NOT TARGET LCM::lcm)
  add_library(LCM::lcm UNKNOWN IMPORTED)
  set_target_properties(LCM::lcm PROPERTIES
    IMPORTED_LOCATION "${LCM_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LCM_INCLUDE_DIR}")
endif()
mark_as_advanced(LCM_INCLUDE_DIR LCM_LIBRARY LCM_GEN_EXECUTABLE)

# asapp_lcm_gen_cpp(<out-var> <output-dir> <file.lcm>...): generate C++ headers with lcm-gen at
# build time; <out-var> receives the list of generated headers (add them to a target's sources).
function(asapp_lcm_gen_cpp out_var out_dir)
  set(headers)
  foreach(lcm_file IN LISTS ARGN)
    get_filename_component(abs ${lcm_file} ABSOLUTE)
    file(STRINGS ${abs} package_line REGEX "^[ \t]*package[ \t]+")
    string(REGEX REPLACE "^[ \t]*package[ \t]+([A-Za-z0-9_.]+).*" "\\1" package "${package_line}")
    string(REPLACE "." "/" package_dir "${package}")
    file(STRINGS ${abs} struct_lines REGEX "^[ \t]*struct[ \t]+")
    foreach(line IN LISTS struct_lines)
      string(REGEX REPLACE "^[ \t]*struct[ \t]+([A-Za-z0-9_]+).*" "\\1" struct_name "${line}")
      list(APPEND headers ${out_dir}/${package_dir}/${struct_name}.hpp)
    endforeach()
    list(APPEND inputs ${abs})
  endforeach()
  add_custom_command(OUTPUT ${headers}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-hpath ${out_dir} ${inputs}
    DEPENDS ${inputs}
    COMMENT "lcm-gen --cpp: ${ARGN}")
  set(${out_var} ${headers} PARENT_SCOPE)
endfunction()
