# The live console in Debian's chromium, headless, driven over the DevTools protocol with Debian's
# python3-websocket (label browser; skipped when either is missing).
add_test(NAME browser_console
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console_browser_test.py $<TARGET_FILE:rigmpc>
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(browser_console PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 120)
