cmake_minimum_required(VERSION 3.18)
project(p2cws VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(P2CWS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(P2CWS_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(P2CWS_WITH_TORCH "Build the LibTorch intention stage" ON)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio dnn calib3d)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)  # the conflict record (src/analytics, src/report)
find_package(PostgreSQL REQUIRED)  # the city database (src/collect, src/report; libpq-dev)

# Where the converted models and the shared evaluation data live; baked in as defaults,
# overridable at run time with P2CWS_MODEL_DIR / P2CWS_DATA_DIR.
set(P2CWS_MODEL_DIR "${CMAKE_SOURCE_DIR}/models/cache" CACHE PATH "Converted model folder")
set(P2CWS_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Shared evaluation data")
set(P2CWS_DEMO_VIDEO "/usr/share/doc/opencv-doc/examples/data/vtest.avi" CACHE FILEPATH
    "Bundled demo video (Debian opencv-doc)")
# The models manifest (P2CWS_MANIFEST at run time); the package points it at
# /usr/share/p2cws/models/manifest (scripts/package.sh).
set(P2CWS_MANIFEST_FILE "${CMAKE_SOURCE_DIR}/models/manifest" CACHE FILEPATH "Models manifest")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# The same arithmetic on every processor: GCC's default -ffp-contract=fast fuses a * b + c into
# one FMA wherever the target has FMA (always on aarch64, never in x86-64's baseline), which
# rounds differently, so an arm64 unit would warn at other times than an amd64 one on the same
# input (found by scripts/cross_arm64.sh: a noisy scenario's first warning 0.4 s earlier). Our
# kernels' FMAs are explicit intrinsics, unaffected.
add_compile_options(-ffp-contract=off)

# AddressSanitizer + UndefinedBehaviorSanitizer for the unit tests (scripts/sanitize.sh builds
# build-asan/ with it, docs/TESTING.md). Any finding aborts the test that triggered it.
option(P2CWS_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(P2CWS_SANITIZE)
  set(P2CWS_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all
                           -fno-omit-frame-pointer)
  add_compile_options(${P2CWS_SANITIZE_FLAGS} -O1)  # -O1: ASan's usual speed/debuggability mix
  add_link_options(${P2CWS_SANITIZE_FLAGS})
endif()

include_directories(${CMAKE_SOURCE_DIR}/src)

add_subdirectory(src)

if(P2CWS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(P2CWS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
