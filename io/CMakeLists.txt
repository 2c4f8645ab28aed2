rigmpc_library(io DEPS rigmpc_model Threads::Threads)
