# The soak runs for minutes: label `soak` (tests/CMakeLists.txt), and a long timeout.
set_property(DIRECTORY APPEND PROPERTY TEST_PROPERTIES TIMEOUT 7200)
