// The core's deterministic elementary functions against libm: float against the double libm
// result, double against the long double one, over wide ranges; errors in ulp of the result.
#include "insole/nav/detmath.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>

namespace dm = insole::nav::detmath;

namespace {

template <typename S> double ulp_error(S got, long double want) {
    if (std::isnan(want)) return std::isnan(got) ? 0.0 : 1e30;
    if (std::isinf(want)) return got == want ? 0.0 : 1e30;
    const S w = static_cast<S>(want);
    S ulp = std::nextafter(std::fabs(w), std::numeric_limits<S>::infinity()) - std::fabs(w);
    if (!(ulp > S(0))) ulp = std::numeric_limits<S>::denorm_min();
    return static_cast<double>(std::fabs(static_cast<long double>(got) - want) / static_cast<long double>(ulp));
}

struct Worst {
    double ulp = 0;
    double at = 0;
};

// Deterministic pseudo-random points, uniform on [lo, hi], plus the ends.
template <typename S, typename F, typename R>
Worst sweep(F f, R ref, double lo, double hi, int n = 200000) {
    Worst w;
    std::uint64_t s = 0x9E3779B97F4A7C15ull;
    for (int i = 0; i <= n; ++i) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        const double t = i == 0 ? 0.0 : (i == n ? 1.0 : static_cast<double>(s >> 11) * 0x1p-53);
        const S x = static_cast<S>(lo + (hi - lo) * t);
        const double e = ulp_error<S>(f(x), ref(x));
        if (e > w.ulp) w = {e, static_cast<double>(x)};
    }
    return w;
}

template <typename S> long double ref_of(long double (*g)(long double), S x) { return g(static_cast<long double>(x)); }

#define CHECK_SWEEP(S, name, lo, hi, bound)                                                          \
    do {                                                                                             \
        const Worst w = sweep<S>([](S x) { return dm::name(x); },                                    \
                                 [](S x) { return std::name(static_cast<long double>(x)); }, lo, hi); \
        std::printf("%-6s %-5s [%g, %g]: max %.2f ulp at %.9g\n", #S, #name, double(lo), double(hi),  \
                    w.ulp, w.at);                                                                    \
        EXPECT_LE(w.ulp, bound) << #name << " at " << w.at;                                          \
    } while (0)

}  // namespace

TEST(DetMath, SinCosFloatAndDouble) {
    CHECK_SWEEP(float, sin, -3.2f, 3.2f, 4.0);
    CHECK_SWEEP(float, cos, -3.2f, 3.2f, 4.0);
    CHECK_SWEEP(float, sin, -1000.0f, 1000.0f, 4.0);
    CHECK_SWEEP(float, cos, -1000.0f, 1000.0f, 4.0);
    CHECK_SWEEP(double, sin, -3.2, 3.2, 4.0);
    CHECK_SWEEP(double, cos, -3.2, 3.2, 4.0);
    CHECK_SWEEP(double, sin, -1e5, 1e5, 4.0);
    CHECK_SWEEP(double, cos, -1e5, 1e5, 4.0);
    CHECK_SWEEP(double, sin, -1e-6, 1e-6, 1.0);
}

TEST(DetMath, AtanAsinFloatAndDouble) {
    CHECK_SWEEP(float, atan, -4.0f, 4.0f, 4.0);
    CHECK_SWEEP(float, atan, -1e6f, 1e6f, 4.0);
    CHECK_SWEEP(float, asin, -1.0f, 1.0f, 4.0);
    CHECK_SWEEP(double, atan, -4.0, 4.0, 4.0);
    CHECK_SWEEP(double, atan, -1e12, 1e12, 4.0);
    CHECK_SWEEP(double, asin, -1.0, 1.0, 4.0);
}

TEST(DetMath, Atan2AllQuadrants) {
    for (const double scale : {1e-30, 1e-3, 1.0, 1e3, 1e30}) {
        double worst_f = 0, worst_d = 0;
        std::uint64_t s = 12345;
        for (int i = 0; i < 100000; ++i) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const double u = static_cast<double>(s >> 11) * 0x1p-53 * 2 - 1;
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const double v = static_cast<double>(s >> 11) * 0x1p-53 * 2 - 1;
            const double y = u * scale, x = v * scale;
            worst_d = std::max(worst_d, ulp_error<double>(dm::atan2(y, x), std::atan2(static_cast<long double>(y), static_cast<long double>(x))));
            const float yf = static_cast<float>(y), xf = static_cast<float>(x);
            worst_f = std::max(worst_f, ulp_error<float>(dm::atan2(yf, xf), std::atan2(static_cast<long double>(yf), static_cast<long double>(xf))));
        }
        std::printf("atan2 scale %g: float max %.2f ulp, double max %.2f ulp\n", scale, worst_f, worst_d);
        EXPECT_LE(worst_f, 4.0);
        EXPECT_LE(worst_d, 4.0);
    }
    // C's conventions for zeros and infinities.
    const double inf = std::numeric_limits<double>::infinity();
    for (const double y : {0.0, -0.0, 1.0, -1.0, inf, -inf})
        for (const double x : {0.0, -0.0, 1.0, -1.0, inf, -inf})
            EXPECT_EQ(dm::atan2(y, x), std::atan2(y, x)) << y << ", " << x;
    EXPECT_TRUE(std::isnan(dm::atan2(std::nan(""), 1.0)));
}

TEST(DetMath, ExpLogCbrtFloatAndDouble) {
    CHECK_SWEEP(float, exp, -87.0f, 88.0f, 4.0);
    CHECK_SWEEP(float, exp, -1.0f, 1.0f, 4.0);
    CHECK_SWEEP(double, exp, -700.0, 709.0, 4.0);
    CHECK_SWEEP(double, exp, -1.0, 1.0, 4.0);
    CHECK_SWEEP(float, log, 1e-30f, 1e30f, 4.0);
    CHECK_SWEEP(float, log, 0.5f, 2.0f, 4.0);
    CHECK_SWEEP(double, log, 1e-300, 1e300, 4.0);
    CHECK_SWEEP(double, log, 0.5, 2.0, 4.0);
    CHECK_SWEEP(double, log, 1e-310, 1e-308, 2.0);  // subnormal
    CHECK_SWEEP(float, cbrt, -1e30f, 1e30f, 4.0);
    CHECK_SWEEP(double, cbrt, -1e300, 1e300, 4.0);
    CHECK_SWEEP(double, cbrt, -8.0, 8.0, 4.0);
    EXPECT_EQ(dm::exp(1000.0), std::numeric_limits<double>::infinity());
    EXPECT_EQ(dm::exp(-1000.0), 0.0);
    EXPECT_EQ(dm::log(0.0), -std::numeric_limits<double>::infinity());
    EXPECT_TRUE(std::isnan(dm::log(-1.0f)));
    EXPECT_EQ(dm::log(1.0), 0.0);
    EXPECT_EQ(dm::exp(0.0f), 1.0f);
    EXPECT_TRUE(std::isnan(dm::sin(std::numeric_limits<float>::infinity())));
    // Huge arguments stay finite and in range (no undefined integer conversion).
    for (const double x : {1e9, -3e15, 1e30}) {
        EXPECT_LE(std::fabs(dm::sin(x)), 1.0);
        EXPECT_LE(std::fabs(dm::cos(static_cast<float>(x))), 1.0f);
    }
}
