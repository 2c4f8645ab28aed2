# The condensed MPC and its QP solvers (DESIGN.md, "Layout"). Sources are globbed from src/.
rigmpc_library(mpc DEPS rigmpc_model Eigen3::Eigen PkgConfig::IPOPT)
