#pragma once
// Two independent jobs on two threads (one after the other without OpenMP).
#include <exception>

namespace fpps {

// Runs a and b on two threads; an exception of either comes out here.
// Passes over clouds inside them run on one thread each (nested regions).
template <class A, class B>
void bothAtOnce(A&& a, B&& b) {
  std::exception_ptr failed[2];
#pragma omp parallel sections num_threads(2)
  {
#pragma omp section
    try {
      a();
    } catch (...) {
      failed[0] = std::current_exception();
    }
#pragma omp section
    try {
      b();
    } catch (...) {
      failed[1] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
}

}  // namespace fpps
