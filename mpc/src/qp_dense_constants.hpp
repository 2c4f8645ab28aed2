#pragma once
// Constants the dense solver's files share (qp_dense.cpp, qp_dense_free.cpp).

#include <cstdint>

namespace rigmpc::dense_detail {

// A new row whose Schur pivot is below this fraction of its diagonal depends on the working set.
constexpr double kDependentTolerance = 1e-11;
// want_[c] of a constraint the warm set does not hold.
constexpr std::int8_t kNotWanted = 2;

// Keep-or-rebuild decisions compare multiply-adds, a rebuild's at twice its count: its
// factorization is a chain of dependent pivots (a square root and a division each), measured at
// about 2.5 cycles per multiply-add against 1.4 for the rotations of a delete (20 rows). Measured
// on the N = 20 closed-loop sequence: p99 2.99 -> 2.94 us against weight 1.
constexpr double kRebuildWeight = 2.0;

}  // namespace rigmpc::dense_detail
