# `cmake --install BUILD [--prefix DIR]`: the binary in bin/, the configuration and scenarios in
# share/rigmpc/ (where the binary looks for them from any working directory: app/config_search.hpp),
# the guides in share/doc/rigmpc/. `cpack -G DEB` in BUILD packs the same tree as a .deb (built
# without RIGMPC_NATIVE, the default, it runs on any x86-64).
install(TARGETS rigmpc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rigmpc)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/CHANGELOG.md ${PROJECT_SOURCE_DIR}/LICENSE
              ${PROJECT_SOURCE_DIR}/docs/commissioning.md
              ${PROJECT_SOURCE_DIR}/docs/design.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_PACKAGE_NAME rigmpc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Model-predictive control of the DC motor and brake lab rig")
set(CPACK_PACKAGE_CONTACT "rigmpc maintainers <rigmpc@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)          # the shared libraries' packages, from dpkg-shlibdeps
set(CPACK_DEBIAN_PACKAGE_DEPENDS "gnuplot-nox | gnuplot, libjs-dygraphs")   # --plot runs gnuplot; the console serves dygraphs
set(CPACK_DEBIAN_PACKAGE_SECTION science)
include(CPack)
