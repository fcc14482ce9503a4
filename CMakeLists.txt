# The FMU binaries and archives from C sources alone, for toolchains without Python:
#
#   cmake -S . -B build/c && cmake --build build/c              # every binary
#   cmake --build build/c --target fmus                        # and the .fmu archives
#
# Every fmu_src/<Id>/model.c is one model, built for each FMI version into
# build/c/fmi<version>/<Id>/binaries/<platform>/<Id>.<so|dll|dylib> (FMI 2.0 and 3.0); the `fmus` target packs
# build/c/fmus/fmi<version>/<Id>.fmu. The flags are those of `python build.py`
# (fmu_src/cmake/cflags.cmake), the headers the committed FMI headers (fmu_src/include/),
# the model descriptions the committed ones that build.py generates from the variable
# tables (fmu_src/<Id>/modelDescription.xml, FMI 3.0: fmu_src/<Id>/fmi3/); no step runs
# Python. docs/guides/hil.md tells how to compile the same sources in another toolchain.
cmake_minimum_required(VERSION 3.13)
project(aspifmu C)

set(ASPI_SRC "${CMAKE_CURRENT_SOURCE_DIR}/fmu_src")
include("${ASPI_SRC}/cmake/cflags.cmake")
set(ASPI_FMI_VERSIONS 2 3 CACHE STRING "FMI versions to build (2, 3 or \"2;3\")")

if(WIN32)
  set(aspi_system WINDOWS)
elseif(APPLE)
  set(aspi_system MACOS)
else()
  set(aspi_system LINUX)
endif()

# binaries/ folder names: FMI 2.0's (linux64, win64, darwin64) and FMI 3.0's (<arch>-<os>)
string(TOLOWER "${CMAKE_SYSTEM_PROCESSOR}" aspi_arch)
if(aspi_arch MATCHES "^(x86_64|amd64|x64)$")
  set(aspi_arch x86_64)
elseif(aspi_arch MATCHES "^(arm64|aarch64)$")
  set(aspi_arch aarch64)
endif()
if(WIN32)
  set(aspi_os windows)
  set(aspi_fmi2_platform win64)
elseif(APPLE)
  set(aspi_os darwin)
  set(aspi_fmi2_platform darwin64)
else()
  string(TOLOWER "${CMAKE_SYSTEM_NAME}" aspi_os)
  set(aspi_fmi2_platform linux64)
endif()
if(NOT aspi_arch STREQUAL "x86_64" AND NOT APPLE)
  # FMI 2.0 names no folder for this machine: use FMI 3.0's name (importers compile sources/)
  set(aspi_fmi2_platform "${aspi_arch}-${aspi_os}")
endif()
set(aspi_fmi3_platform "${aspi_arch}-${aspi_os}")

file(GLOB aspi_model_files RELATIVE "${ASPI_SRC}" "${ASPI_SRC}/*/model.c")
file(GLOB aspi_core_files "${ASPI_SRC}/sources/*.c" "${ASPI_SRC}/sources/*.h")
list(SORT aspi_core_files)
add_custom_target(fmus)

# One FMU binary, and its archive for the `fmus` target.
function(aspi_fmu model version)
  set(target "${model}_fmi${version}")
  set(out "${CMAKE_CURRENT_BINARY_DIR}/fmi${version}/${model}")
  file(GLOB own "${ASPI_SRC}/${model}/*.c" "${ASPI_SRC}/${model}/*.h")
  list(SORT own)
  # sources/ of the FMU (flat) and the C files compiled, as aspifmu.fmubuild.sources has them
  set(packed)
  set(compiled)
  foreach(f IN LISTS aspi_core_files own)
    get_filename_component(name "${f}" NAME)
    if(version EQUAL 2 AND name MATCHES "^fmi3_")
      continue()
    endif()
    list(APPEND packed "${f}")
    if(name MATCHES "\\.c$" AND NOT (version EQUAL 3 AND name MATCHES "^fmi2_glue_"))
      list(APPEND compiled "${f}")
    endif()
  endforeach()
  set(includes "${ASPI_SRC}/sources" "${ASPI_SRC}/${model}" "${ASPI_SRC}/include/fmi2")
  if(version EQUAL 3)
    list(APPEND includes "${ASPI_SRC}/include/fmi3")
    file(GLOB headers "${ASPI_SRC}/include/fmi2/*.h" "${ASPI_SRC}/include/fmi3/*.h")
    list(APPEND packed ${headers})
    set(platform "${aspi_fmi3_platform}")
    set(description "${ASPI_SRC}/${model}/fmi3/modelDescription.xml")
    list(APPEND packed "${ASPI_SRC}/${model}/fmi3/buildDescription.xml")
  else()
    set(platform "${aspi_fmi2_platform}")
    set(description "${ASPI_SRC}/${model}/modelDescription.xml")
  endif()

  add_library(${target} SHARED ${compiled})
  target_include_directories(${target} PRIVATE ${includes})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME "${model}" PREFIX "" NO_SONAME ON
                        LIBRARY_OUTPUT_DIRECTORY "${out}/binaries/${platform}"
                        RUNTIME_OUTPUT_DIRECTORY "${out}/binaries/${platform}")
  if(MSVC)
    target_compile_options(${target} PRIVATE ${ASPI_C_FLAGS_MSVC})
  else()
    target_compile_options(${target} PRIVATE ${ASPI_C_FLAGS_GNU} ${ASPI_SHARED_FLAGS_${aspi_system}})
    foreach(flag IN LISTS ASPI_FMU_LINK_FLAGS_${aspi_system})
      if(flag MATCHES "^-l(.+)$")
        target_link_libraries(${target} PRIVATE "${CMAKE_MATCH_1}")
      elseif(NOT flag STREQUAL "-shared")  # add_library(SHARED) links a shared library
        target_link_options(${target} PRIVATE "${flag}")
      endif()
    endforeach()
  endif()

  set(fmu "${CMAKE_CURRENT_BINARY_DIR}/fmus/fmi${version}/${model}.fmu")
  string(REPLACE ";" "|" packed_arg "${packed}")  # one argument of the command
  add_custom_command(
    OUTPUT "${fmu}"
    COMMAND "${CMAKE_COMMAND}" "-DSTAGE=${CMAKE_CURRENT_BINARY_DIR}/stage/fmi${version}/${model}"
            "-DFMU=${fmu}" "-DDESCRIPTION=${description}" "-DBINARY=$<TARGET_FILE:${target}>"
            "-DBINARY_DIR=${platform}" "-DSOURCES=${packed_arg}" "-DMODEL=${model}"
            "-DDOC_FRAGMENT=${ASPI_SRC}/${model}/documentation.html"
            "-DLICENSE=${CMAKE_CURRENT_SOURCE_DIR}/LICENSE"
            -P "${ASPI_SRC}/cmake/pack_fmu.cmake"
    DEPENDS ${target} "${description}" ${packed} "${ASPI_SRC}/${model}/documentation.html"
            "${ASPI_SRC}/cmake/pack_fmu.cmake"
    COMMENT "Packing ${fmu}"
    VERBATIM)
  add_custom_target(${target}_fmu DEPENDS "${fmu}")
  add_dependencies(fmus ${target}_fmu)
endfunction()

foreach(model_file IN LISTS aspi_model_files)
  get_filename_component(model_dir "${model_file}" DIRECTORY)
  foreach(version IN LISTS ASPI_FMI_VERSIONS)
    aspi_fmu("${model_dir}" "${version}")
  endforeach()
endforeach()
