// The array fusion's one instantiation per precision (array_fusion.hpp declares them extern), so
// it is compiled once, with the core's flags (on the Cortex-M4: the hot-code optimisation of
// firmware/nav/CMakeLists.txt), whatever includes it.
#include "insole/nav/array_fusion.hpp"

namespace insole::nav {

template class ArrayFusion<float>;
template class ArrayFusion<double>;

}  // namespace insole::nav
