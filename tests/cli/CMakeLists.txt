# The command line end to end (label cli): rigmpc run --learnt across runs (learnt_test.sh), the
# robustness failure list (robustness_failures_test.sh) and attribution (robustness_attribution_test.sh).
add_test(NAME cli_learnt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/learnt_test.sh $<TARGET_FILE:rigmpc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_learnt PROPERTIES LABELS cli TIMEOUT 120)
# rigmpc robustness names the steps past the overshoot bound under each plant that fails it.
add_test(NAME cli_robustness_failures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robustness_failures_test.sh $<TARGET_FILE:rigmpc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_robustness_failures PROPERTIES LABELS cli TIMEOUT 120)
# rigmpc robustness attributes the misses to the knobs and steps, in the terminal and report.json.
add_test(NAME cli_robustness_attribution COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robustness_attribution_test.sh $<TARGET_FILE:rigmpc> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_robustness_attribution PROPERTIES LABELS cli TIMEOUT 120)
