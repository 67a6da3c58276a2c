cmake_minimum_required(VERSION 3.16)
project(isocast VERSION 0.4.0 LANGUAGES C CXX)

option(ISC_WITH_OSMESA "Build the OpenGL 1.x depth pass on OSMesa" ON)
option(ISC_BUILD_TESTS "Build the tests" ON)
option(ISC_BUILD_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(ISC_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
set(ISC_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra)
if(ISC_NATIVE)
  add_compile_options(-march=native)
endif()
if(ISC_SANITIZE)
  add_compile_options(-fsanitize=${ISC_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ISC_SANITIZE})
endif()
# libFuzzer: coverage instrumentation for everything; the fuzz_* targets
# link the fuzzer's main (fuzz/CMakeLists.txt). Needs clang.
if(ISC_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ISC_BUILD_FUZZ needs clang (CC=clang CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
endif()

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# --- the library -----------------------------------------------------------
file(GLOB ISC_CORE_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/volume/*.cpp
  ${PROJECT_SOURCE_DIR}/src/accel/*.cpp
  ${PROJECT_SOURCE_DIR}/src/trace/*.cpp
  ${PROJECT_SOURCE_DIR}/src/shade/*.cpp
  ${PROJECT_SOURCE_DIR}/src/render/*.cpp
  ${PROJECT_SOURCE_DIR}/src/bsurf/*.cpp
  ${PROJECT_SOURCE_DIR}/src/gl/*.cpp)
file(GLOB ISC_CAPI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/capi/*.cpp)

# The core as a static library, so unit tests can link its internals.
add_library(isocast_core STATIC ${ISC_CORE_SOURCES})
target_include_directories(isocast_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(isocast_core PUBLIC ISC_BUILDING_LIBRARY)
set_target_properties(isocast_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
find_path(GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)
target_include_directories(isocast_core PRIVATE ${GLM_INCLUDE_DIR})
target_link_libraries(isocast_core PUBLIC Threads::Threads)
# All GL code lives in src/gl/; without OSMesa the CPU rasterizer does its work.
if(ISC_WITH_OSMESA)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  target_link_libraries(isocast_core PUBLIC PkgConfig::OSMESA)
  target_compile_definitions(isocast_core PUBLIC ISC_HAVE_OSMESA=1)
endif()

add_library(isocast SHARED ${ISC_CAPI_SOURCES})
target_link_libraries(isocast PRIVATE isocast_core)
target_include_directories(isocast PUBLIC ${PROJECT_SOURCE_DIR}/include)
set_target_properties(isocast PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${PROJECT_SOURCE_DIR}/capi/isocast.map)
target_link_options(isocast PRIVATE
  -Wl,--version-script=${PROJECT_SOURCE_DIR}/capi/isocast.map)
# clang links sanitizer runtimes into executables only, so an instrumented
# shared library has undefined references until then.
if(NOT (ISC_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "Clang"))
  target_link_options(isocast PRIVATE -Wl,--no-undefined)
endif()

# --- the CLI, on the public header only -------------------------------------
add_subdirectory(src/cli)

# --- tests --------------------------------------------------------------------
if(ISC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# fuzz/: the libFuzzer targets (ISC_BUILD_FUZZ) and, in every build with
# tests, their replay drivers that ctest runs over the committed corpora.
if(ISC_BUILD_FUZZ OR ISC_BUILD_TESTS)
  if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/CMakeLists.txt)
    add_subdirectory(fuzz)
  elseif(ISC_BUILD_FUZZ)
    message(WARNING "ISC_BUILD_FUZZ: this version has no fuzz targets (fuzz/README.md)")
  endif()
endif()
