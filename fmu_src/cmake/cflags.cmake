# The compiler flags of the FMU binaries for CMakeLists.txt: the same lists, under the same
# names, as python/aspifmu/fmubuild/cflags.py, where they are explained (CMake cannot read
# Python, and the CMake build must not run it). tests/test_cmake.py asserts the two are
# equal, so that a CMake-built and a Python-built binary compute the same bits.
set(ASPI_C_FLAGS_GNU -std=c99 -Wall -Wextra -Wpedantic -Werror -O3 -ffp-contract=off)
set(ASPI_C_FLAGS_MSVC /std:c11 /W3 /O2 /fp:precise)
set(ASPI_SHARED_FLAGS_LINUX -fPIC -fvisibility=hidden)
set(ASPI_SHARED_FLAGS_MACOS -fPIC -fvisibility=hidden)
set(ASPI_SHARED_FLAGS_WINDOWS -fvisibility=hidden)
set(ASPI_FMU_LINK_FLAGS_LINUX -shared -lm)
set(ASPI_FMU_LINK_FLAGS_MACOS -shared)
set(ASPI_FMU_LINK_FLAGS_WINDOWS -shared)
