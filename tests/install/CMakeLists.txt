# The installed rigmpc from a directory outside the source tree (label install): install_test.sh
# installs this build to a temporary prefix and runs the README's main command there.
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 120)
