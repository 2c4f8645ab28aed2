# The live operator console: an HTTP server on its own threads (Debian's cpp-httplib) that streams
# the loop's ticks to a page and hands the operator's input to the loop's mailbox.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
rigmpc_library(console DEPS rigmpc_control rigmpc_io nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads)
# The chart library the page uses, served from Debian's package (libjs-dygraphs), never fetched.
target_compile_definitions(rigmpc_console PRIVATE RIGMPC_DYGRAPHS_DIR="/usr/share/javascript/dygraphs")
