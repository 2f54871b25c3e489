# Helpers shared by every agrivo target.

# Warnings for our own code (never for third-party headers).
function(agrivo_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                         -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual
                         -Wnull-dereference -Wdouble-promotion -Wformat=2)
  if(AGRIVO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(AGRIVO_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                           -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# agrivo_add_library(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# Creates target agrivo_<NAME>, alias agrivo::<NAME>, installs it and its headers.
function(agrivo_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target agrivo_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(agrivo::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME agrivo_${name})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  agrivo_set_warnings(${target})
  install(TARGETS ${target} EXPORT agrivoTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/agrivo/${name}
          FILES_MATCHING PATTERN "*.h")
endfunction()

# The compile definitions every test executable has (where the data and scratch folders are).
function(agrivo_test_definitions target)
  target_compile_definitions(${target} PRIVATE
    AGRIVO_SHARED_DATA_DIR="${AGRIVO_SHARED_DATA_DIR}"
    AGRIVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AGRIVO_TEST_TMP_DIR="${CMAKE_BINARY_DIR}/test_tmp")
endfunction()

# agrivo_add_test(NAME SOURCES ... DEPS ... [LABELS ...])
# One GoogleTest executable registered with CTest (each TEST becomes a CTest case).
function(agrivo_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  agrivo_test_definitions(${name})
  agrivo_set_warnings(${name})
  # The headers nearly every test includes, compiled once for all tests (tests/CMakeLists.txt).
  if(TARGET agrivo_test_pch)
    target_precompile_headers(${name} REUSE_FROM agrivo_test_pch)
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
