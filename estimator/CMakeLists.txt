rigmpc_library(estimator DEPS rigmpc_model)
