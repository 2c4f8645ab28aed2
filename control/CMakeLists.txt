rigmpc_library(control DEPS $<TARGET_NAME_IF_EXISTS:rigmpc_mpc> rigmpc_estimator rigmpc_model Threads::Threads)
