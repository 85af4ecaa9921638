// Every class template of the core instantiated in both precisions, so that the whole header-
// only core, not only what navigator.cpp happens to use, is compiled with the core's strict
// warning set (-Wall -Wextra -Wshadow -Wconversion -Wdouble-promotion -Wsign-conversion -Werror,
// see CMakeLists.txt) on the host and on the Cortex-M4 target (issue 7).
#include "insole/nav/array_fusion.hpp"
#include "insole/nav/ekf.hpp"
#include "insole/nav/mag_calibration.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/qsf_detector.hpp"
#include "insole/nav/shoe.hpp"

namespace insole::nav {

template class ErrorStateEkf<float>;
template class ErrorStateEkf<double>;
template class ErrorStateEkf<float, CovariancePredict::Dense>;
template class ErrorStateEkf<double, CovariancePredict::Dense>;
template class StanceMagAccumulator<float>;
template class StanceMagAccumulator<double>;
template class QsfDetector<float>;
template class QsfDetector<double>;
template class ShoeDetector<float>;
template class ShoeDetector<double>;
template struct MagCalibration<float>;
template struct MagCalibration<double>;

}  // namespace insole::nav
