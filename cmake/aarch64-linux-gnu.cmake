# Cross toolchain for arm64 on Debian 12 multiarch (scripts/cross_arm64.sh): the
# crossbuild-essential-arm64 compilers, the :arm64 -dev packages' libraries and CMake configs
# under /usr/lib/aarch64-linux-gnu, and qemu-aarch64-static to run what is built (test
# discovery, CTest).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static)
set(PKG_CONFIG_EXECUTABLE aarch64-linux-gnu-pkg-config CACHE FILEPATH "pkg-config for arm64")
# Programs (protoc, python) are the build machine's; libraries and packages the target's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
