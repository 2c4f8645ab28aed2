rigmpc_library(model DEPS Eigen3::Eigen yaml-cpp)
