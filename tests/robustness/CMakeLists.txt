# The whole plant family (about a minute on 2 cores): label robustness_full, and soak so that the
# default run (-LE soak) keeps to the 10-plant subset while CI's long step runs it.
add_test(NAME robustness_full
         COMMAND test_robustness --gtest_also_run_disabled_tests --gtest_filter=RobustnessFull.*
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(robustness_full PROPERTIES LABELS "robustness_full;soak" TIMEOUT 900)
