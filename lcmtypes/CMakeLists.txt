# The CRED message types. Every lcmtypes/cred_<name>_t.lcm (package cred) is
# generated at build time by lcm-gen into C++ headers:
#
#   #include "lcmtypes/cred/<name>_t.hpp"     // C++ type cred::<name>_t
#
# available to every target that links cred_lcmtypes. When a JDK and
# /usr/share/java/lcm.jar are present, the same types are compiled into
# ${CMAKE_CURRENT_BINARY_DIR}/cred_types.jar (target cred_types_jar, part of
# ALL) for lcm-spy; tools/cred-spy finds it there.

file(GLOB cred_lcm_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cred_*_t.lcm)
list(SORT cred_lcm_files)
if(NOT cred_lcm_files)
  message(FATAL_ERROR "cred: no lcmtypes/cred_*_t.lcm files found")
endif()

set(cred_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(cred_cpp_dir ${cred_generated_dir}/lcmtypes)
set(cred_java_dir ${cred_generated_dir}/java)

set(cred_type_names)
set(cred_cpp_headers)
set(cred_java_sources)
foreach(lcm_file ${cred_lcm_files})
  get_filename_component(base ${lcm_file} NAME_WE)   # cred_belief_t
  string(REGEX REPLACE "^cred_" "" type_name ${base}) # belief_t
  list(APPEND cred_type_names ${type_name})
  list(APPEND cred_cpp_headers ${cred_cpp_dir}/cred/${type_name}.hpp)
  list(APPEND cred_java_sources ${cred_java_dir}/cred/${type_name}.java)
endforeach()

# lcm-gen does not create its output directory; the generated headers include
# each other as "lcmtypes/cred/<name>_t.hpp" (--cpp-include).
add_custom_command(
  OUTPUT ${cred_cpp_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${cred_cpp_dir}
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${cred_cpp_dir}
          --cpp-include lcmtypes ${cred_lcm_files}
  DEPENDS ${cred_lcm_files}
  COMMENT "lcm-gen: C++ headers for the CRED message types"
  VERBATIM)
add_custom_target(cred_lcmtypes_cpp DEPENDS ${cred_cpp_headers})

add_library(cred_lcmtypes INTERFACE)
add_dependencies(cred_lcmtypes cred_lcmtypes_cpp)
# SYSTEM: the generated code is not ours to keep warning-free.
target_include_directories(cred_lcmtypes SYSTEM INTERFACE ${cred_generated_dir})
target_link_libraries(cred_lcmtypes INTERFACE PkgConfig::LCM)

if(Java_FOUND AND Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
  set(cred_types_jar ${CMAKE_CURRENT_BINARY_DIR}/cred_types.jar)
  set(cred_java_classes ${CMAKE_CURRENT_BINARY_DIR}/java_classes)
  add_custom_command(
    OUTPUT ${cred_types_jar}
    COMMAND ${CMAKE_COMMAND} -E remove_directory ${cred_java_classes}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${cred_java_dir} ${cred_java_classes}
    COMMAND ${LCM_GEN} --java --jpath ${cred_java_dir} ${cred_lcm_files}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${cred_java_classes}
            ${cred_java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${cred_types_jar} -C ${cred_java_classes} .
    DEPENDS ${cred_lcm_files}
    COMMENT "lcm-gen + javac + jar: ${cred_types_jar} for lcm-spy"
    VERBATIM)
  add_custom_target(cred_types_jar ALL DEPENDS ${cred_types_jar})
else()
  message(STATUS "cred: no JDK or /usr/share/java/lcm.jar (liblcm-java): "
                 "the lcm-spy types jar will not be built")
endif()
