# cmake -P pack_fmu.cmake: packs one FMU archive from a CMake build (the `fmus` target of
# CMakeLists.txt). Arguments (-D): STAGE (an empty folder to assemble the FMU in), FMU (the
# .fmu to write), DESCRIPTION (modelDescription.xml), BINARY and BINARY_DIR (the built
# library and its folder under binaries/), SOURCES (the files of sources/, '|'-separated),
# DOC_FRAGMENT (fmu_src/<Id>/documentation.html), LICENSE (the project's LICENSE), MODEL.
# documentation/index.html is the model's fragment in a page of its own; the Python build
# adds the generated variable table and the model's sections of docs/model.md to it.
file(REMOVE_RECURSE "${STAGE}")
file(MAKE_DIRECTORY "${STAGE}/binaries/${BINARY_DIR}" "${STAGE}/sources" "${STAGE}/documentation")
configure_file("${DESCRIPTION}" "${STAGE}/modelDescription.xml" COPYONLY)
get_filename_component(binary_name "${BINARY}" NAME)
configure_file("${BINARY}" "${STAGE}/binaries/${BINARY_DIR}/${binary_name}" COPYONLY)
string(REPLACE "|" ";" SOURCES "${SOURCES}")
foreach(src IN LISTS SOURCES)
  get_filename_component(name "${src}" NAME)
  configure_file("${src}" "${STAGE}/sources/${name}" COPYONLY)
endforeach()
file(READ "${DOC_FRAGMENT}" fragment)
file(WRITE "${STAGE}/documentation/index.html"
     "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>${MODEL}</title></head><body>\n"
     "<h1>${MODEL}</h1>\n${fragment}</body></html>\n")
configure_file("${LICENSE}" "${STAGE}/documentation/LICENSE.txt" COPYONLY)
get_filename_component(fmu_dir "${FMU}" DIRECTORY)
file(MAKE_DIRECTORY "${fmu_dir}")
file(REMOVE "${FMU}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E tar cf "${FMU}" --format=zip
                        modelDescription.xml binaries sources documentation
                WORKING_DIRECTORY "${STAGE}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "packing ${FMU} failed (${rc})")
endif()
