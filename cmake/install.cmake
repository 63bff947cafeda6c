# `cmake --install build/release --prefix P`: the library with its headers (the generated ones too), a CMake package
# (P/lib/cmake/emff: find_package(emff CONFIG) gives emff::emff and finds the dependencies) and a pkg-config file
# (P/lib/pkgconfig/emff.pc). The CLI, the report renderer and the Python package install from their own folders.
include(CMakePackageConfigHelpers)

install(TARGETS emff EXPORT emffTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/emff ${PROJECT_BINARY_DIR}/include/emff
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")

set(EMFF_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/emff)
install(EXPORT emffTargets NAMESPACE emff:: DESTINATION ${EMFF_CMAKE_DIR})
configure_package_config_file(cmake/emffConfig.cmake.in ${PROJECT_BINARY_DIR}/emffConfig.cmake
                              INSTALL_DESTINATION ${EMFF_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/emffConfigVersion.cmake COMPATIBILITY SameMinorVersion)
# libemff is static: its private dependencies are the user's link dependencies, found again by emffConfig.cmake;
# SLICOT has no CMake package of its own, so our finder goes along.
install(FILES ${PROJECT_BINARY_DIR}/emffConfig.cmake ${PROJECT_BINARY_DIR}/emffConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/FindSLICOT.cmake
        DESTINATION ${EMFF_CMAKE_DIR})

# Relocatable: the prefix is found from the .pc file's own folder, so `cmake --install --prefix P` needs no reconfigure.
file(RELATIVE_PATH EMFF_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(cmake/emff.pc.in ${PROJECT_BINARY_DIR}/emff.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/emff.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
