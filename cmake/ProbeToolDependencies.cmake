# Finds Debian's packages. OpenCV comes as separate -dev packages per module, which ship no
# CMake config, so each module is found as a plain library.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(probetool_opencv INTERFACE)
target_include_directories(probetool_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
foreach(module core imgproc calib3d photo)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  target_link_libraries(probetool_opencv INTERFACE ${OPENCV_${module}_LIBRARY})
endforeach()
# imgcodecs and videoio (with ~200 libraries behind them) are linked only by the module
# libprobetool_cvio.so, which core dlopens on first use (core/opencv_io.hpp), and by the
# tests and tools that write images or videos themselves.
add_library(probetool_opencv_io INTERFACE)
foreach(module imgcodecs videoio)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  target_link_libraries(probetool_opencv_io INTERFACE probetool_opencv ${OPENCV_${module}_LIBRARY})
endforeach()

pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)

find_path(MRCAL_INCLUDE_DIR mrcal/mrcal.h REQUIRED)
find_library(MRCAL_LIBRARY mrcal REQUIRED)
add_library(probetool_mrcal INTERFACE)
target_include_directories(probetool_mrcal SYSTEM INTERFACE ${MRCAL_INCLUDE_DIR}/mrcal)
target_link_libraries(probetool_mrcal INTERFACE ${MRCAL_LIBRARY})

find_package(OpenEXR REQUIRED)
find_package(Ceres REQUIRED)
find_package(nlohmann_json REQUIRED)

# Photographs: EXIF (exiv2), camera RAW (LibRaw, the thread-safe build), JPEG (libjpeg-turbo)
# and TIFF/DNG writing (libtiff).
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
pkg_check_modules(LIBRAW REQUIRED IMPORTED_TARGET libraw_r)
pkg_check_modules(LIBTIFF REQUIRED IMPORTED_TARGET libtiff-4)
pkg_check_modules(LIBJPEG REQUIRED IMPORTED_TARGET libjpeg)
