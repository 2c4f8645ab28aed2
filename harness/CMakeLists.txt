# The closed-loop harness: the simulation setup (the rig config with an emulator), Simulate() on
# the in-process emulator with the fast clock, the scenario lists, the plant-family runs and the
# recorded QP sequences. Used by the app (compare, sweep, bench, robustness, run --family-plant),
# the benchmarks and the tests.
rigmpc_library(harness DEPS rigmpc_control rigmpc_io nlohmann_json::nlohmann_json)
