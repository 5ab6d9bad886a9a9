# Debian packages: `cpack -G DEB` in the build folder writes
#   opo_<version>_<arch>.deb      the opo binary and its data in /usr/share/opo (component runtime);
#                                 its Depends are the Debian library packages dpkg-shlibdeps finds;
#   opo-dev_<version>_<arch>.deb  headers, libraries and the CMake package (component dev); it
#                                 depends on opo and on the -dev packages opoConfig.cmake finds.
# scripts/check_deb.sh installs them with apt in a clean Debian 12 root and runs opo there.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME opo)
set(CPACK_PACKAGE_VENDOR "opo")
set(CPACK_PACKAGE_CONTACT "opo maintainers <opo@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Object-level active SLAM and observation planning for a mobile manipulator")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.invalid/opo")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME opo)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME opo-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "opo (= ${PROJECT_VERSION}), libeigen3-dev, libyaml-cpp-dev, nlohmann-json3-dev, libspdlog-dev, libboost-dev, libceres-dev, libfcl-dev, liboctomap-dev, libopencv-dev, libpcl-dev, libembree-dev, libassimp-dev, libcli11-dev, librosbag-dev, libsensor-msgs-dev")
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION "The opo command and its configs, robot models and bundled scenes")
set(CPACK_COMPONENT_DEV_DESCRIPTION "opo's headers, libraries and CMake package (find_package(opo))")
include(CPack)
