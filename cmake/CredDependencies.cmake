# Finds every dependency the standard way and fails at configure time naming
# the Debian package that provides it (deploy/setup.sh installs them all).

macro(cred_require found debian_package what)
  if(NOT ${found})
    message(FATAL_ERROR
      "cred: ${what} not found. Install the Debian package '${debian_package}' "
      "(or run deploy/setup.sh, which installs everything cred needs).")
  endif()
endmacro()

find_package(Threads REQUIRED)

find_package(PkgConfig QUIET)
cred_require(PKG_CONFIG_FOUND pkg-config "pkg-config")

# LCM ships no CMake package; its .pc needs glib, which liblcm-dev forgets.
pkg_check_modules(GLIB QUIET glib-2.0)
cred_require(GLIB_FOUND libglib2.0-dev "glib-2.0 (needed by LCM's pkg-config file)")
pkg_check_modules(LCM QUIET IMPORTED_TARGET lcm)
cred_require(LCM_FOUND liblcm-dev "LCM (pkg-config module 'lcm')")
# libsodium: the HMAC-SHA-256 that authenticates the messages of a session.
pkg_check_modules(SODIUM QUIET IMPORTED_TARGET libsodium)
cred_require(SODIUM_FOUND libsodium-dev "libsodium (pkg-config module 'libsodium')")
find_program(LCM_GEN lcm-gen)
cred_require(LCM_GEN liblcm-bin "lcm-gen")

find_package(Eigen3 3.3 QUIET NO_MODULE)
cred_require(Eigen3_FOUND libeigen3-dev "Eigen3")
find_package(Ceres QUIET)
cred_require(Ceres_FOUND libceres-dev "Ceres Solver")
find_package(SQLite3 QUIET)
cred_require(SQLite3_FOUND libsqlite3-dev "SQLite3")
find_package(box2d QUIET)
cred_require(box2d_FOUND libbox2d-dev "Box2D 2.4")
# mujoco's config requires Qhull's config to be present.
find_package(Qhull QUIET)
cred_require(Qhull_FOUND libqhull-dev "Qhull (required by MuJoCo's CMake package)")
find_package(mujoco QUIET)
cred_require(mujoco_FOUND libmujoco-dev "MuJoCo 2.2")
find_package(CLI11 QUIET)
cred_require(CLI11_FOUND libcli11-dev "CLI11")
find_package(nlohmann_json 3 QUIET)
cred_require(nlohmann_json_FOUND nlohmann-json3-dev "nlohmann-json")
find_package(spdlog QUIET)
cred_require(spdlog_FOUND libspdlog-dev "spdlog")

# libosmium is header-only and ships no CMake package on Debian.
find_path(OSMIUM_INCLUDE_DIR osmium/osm.hpp)
cred_require(OSMIUM_INCLUDE_DIR libosmium2-dev "libosmium (osmium/osm.hpp)")
find_path(PROTOZERO_INCLUDE_DIR protozero/version.hpp)
cred_require(PROTOZERO_INCLUDE_DIR libprotozero-dev "protozero (osmium's PBF reader)")
find_package(BZip2 QUIET)
cred_require(BZIP2_FOUND libbz2-dev "bzip2 (for .osm.bz2 maps)")
find_package(ZLIB QUIET)
cred_require(ZLIB_FOUND zlib1g-dev "zlib (for .osm.pbf/.osm.gz maps)")
find_package(EXPAT QUIET)
cred_require(EXPAT_FOUND libexpat1-dev "expat (for .osm XML maps)")
# cpp-httplib: Debian 12 builds it as a shared library with a pkg-config file.
pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
cred_require(HTTPLIB_FOUND libcpp-httplib-dev "cpp-httplib (the web collector's HTTP server)")
add_library(cred_osmium INTERFACE)
target_include_directories(cred_osmium SYSTEM INTERFACE ${OSMIUM_INCLUDE_DIR} ${PROTOZERO_INCLUDE_DIR})
target_link_libraries(cred_osmium INTERFACE BZip2::BZip2 ZLIB::ZLIB EXPAT::EXPAT Threads::Threads)

# Offscreen pictures of the tabletop: MuJoCo renders into an EGL context
# (Mesa's surfaceless platform needs libegl-mesa0 and libgl1-mesa-dri at run
# time) and the frames are written as PNG.
# FindOpenGL defines OpenGL::EGL only next to GLVND's libOpenGL.
find_package(OpenGL QUIET COMPONENTS OpenGL EGL)
if(TARGET OpenGL::EGL)
  set(CRED_EGL_FOUND TRUE)
endif()
cred_require(CRED_EGL_FOUND "libegl-dev libopengl-dev" "EGL with GLVND's libOpenGL (target OpenGL::EGL)")
find_package(PNG QUIET)
cred_require(PNG_FOUND libpng-dev "libpng")

if(CRED_BUILD_TESTS)
  find_package(GTest QUIET)
  cred_require(GTest_FOUND "libgtest-dev libgmock-dev" "GoogleTest")
endif()
if(CRED_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  cred_require(benchmark_FOUND libbenchmark-dev "Google Benchmark")
endif()

# The Java types jar for lcm-spy is optional: built only when a JDK is present.
find_package(Java QUIET COMPONENTS Development)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
