// The magnetometer fits in double, instantiated once for the host tools and tests (see the end of
// insole/nav/mag_calibration.hpp); the board does not fit ellipses, so the cross build has no
// copy of this unit.
#define INSOLE_NAV_INSTANTIATE_FITS
#include "insole/nav/mag_calibration.hpp"

namespace insole::nav {

template MagCalStatus fit_ellipse<double>(const Vec2<double>*, std::size_t, MagCalibration<double>&);
template MagCalStatus fit_ellipsoid<double>(const Vec3<double>*, std::size_t, MagCalibration<double>&);

}  // namespace insole::nav
