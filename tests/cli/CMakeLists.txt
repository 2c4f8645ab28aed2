# The command line end to end (label cli): rigmpc run --learnt across runs (learnt_test.sh).
add_test(NAME cli_learnt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/learnt_test.sh $<TARGET_FILE:rigmpc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_learnt PROPERTIES LABELS cli TIMEOUT 120)
