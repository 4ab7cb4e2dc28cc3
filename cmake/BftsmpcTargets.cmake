# Helpers shared by every target of the project.

set(BFTSMPC_WARNINGS -Wall -Wextra -Wpedantic)

# Targets that are DDS-free cores; checked by bftsmpc_check_core_libraries_are_dds_free().
set_property(GLOBAL PROPERTY BFTSMPC_CORE_LIBRARIES "")

# bftsmpc_core_library(NAME SOURCES... ) : a static library that must never reach a DDS package.
function(bftsmpc_core_library name)
  add_library(${name} STATIC ${ARGN})
  add_library(bftsmpc::${name} ALIAS ${name})
  target_compile_options(${name} PRIVATE ${BFTSMPC_WARNINGS})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  set_property(GLOBAL APPEND PROPERTY BFTSMPC_CORE_LIBRARIES ${name})
endfunction()

# bftsmpc_gtest(NAME SOURCES... LIBS libs...) : one CTest entry per test case, each with a timeout.
# DDS domain ids are 0..101 (transport::kMaxDomainId) and almost every id has its test. The tests
# that share the pool 38, 93..98 (belief service isolation, monitor graph, record/replay,
# CommonRoad over DDS, multihost, standalone) hold this lock, so no two of them run at once.
set(BFTSMPC_DDS_POOL_LOCK dds_domain_pool_38_93_98)

function(bftsmpc_gtest name)
  cmake_parse_arguments(T "" "TIMEOUT;RESOURCE_LOCK" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 60)
  endif()
  # RESOURCE_LOCK: ctest never runs two tests holding the same lock at once (BFTSMPC_DDS_POOL_LOCK
  # below: tests that share DDS domain ids).
  set(_props TIMEOUT ${T_TIMEOUT})
  if(T_RESOURCE_LOCK)
    list(APPEND _props RESOURCE_LOCK ${T_RESOURCE_LOCK})
  endif()
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${BFTSMPC_WARNINGS})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${_props})
endfunction()

set(BFTSMPC_DDS_PACKAGES fastrtps fastcdr CycloneDDS::ddsc CycloneDDS::idl ddsc)

function(_bftsmpc_collect_links target out_var)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue cur)
    if(cur IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${cur})
    if(TARGET ${cur})
      get_target_property(aliased ${cur} ALIASED_TARGET)
      if(aliased)
        list(APPEND queue ${aliased})
      endif()
      foreach(prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
        get_target_property(libs ${cur} ${prop})
        if(libs)
          foreach(l ${libs})
            string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
            list(APPEND queue ${l})
          endforeach()
        endif()
      endforeach()
    endif()
  endwhile()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

function(bftsmpc_check_core_libraries_are_dds_free)
  get_property(cores GLOBAL PROPERTY BFTSMPC_CORE_LIBRARIES)
  foreach(core ${cores})
    _bftsmpc_collect_links(${core} reached)
    foreach(dds ${BFTSMPC_DDS_PACKAGES})
      if(dds IN_LIST reached)
        message(FATAL_ERROR "bftsmpc: core library '${core}' links the DDS package '${dds}'. "
                            "Core libraries must stay DDS-free; move the DDS code into libs/transport or a service.")
      endif()
    endforeach()
    foreach(l ${reached})
      if(l MATCHES "(fastrtps|fastcdr|ddsc)")
        message(FATAL_ERROR "bftsmpc: core library '${core}' links '${l}', which looks like a DDS package.")
      endif()
    endforeach()
  endforeach()
  list(LENGTH cores n)
  message(STATUS "bftsmpc: ${n} core libraries checked DDS-free: ${cores}")
endfunction()
