// The counting allocation functions of tests/qp (see ../qp/alloc_counter.hpp), linked into
// test_sparse as well: one definition, two executables.
#include "../qp/alloc_counter.cpp"  // NOLINT(bugprone-suspicious-include)
