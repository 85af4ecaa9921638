// The transition matrix F of ekf.hpp against a finite-difference Jacobian of the mechanization.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "insole/nav/ekf.hpp"
#include "insole/nav/mag_features.hpp"
#include "insole/nav/strapdown.hpp"

using namespace insole::nav;

namespace {

// Rotation vector of a small rotation matrix.
Vec3<double> log_so3(const Mat3<double>& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.axis() * aa.angle();
}

NominalState<double> perturb(const NominalState<double>& x, const VecN<double>& dx) {
    NominalState<double> y = x;
    ErrorStateEkf<double>::inject(y, dx);
    return y;
}

VecN<double> difference(const NominalState<double>& truth, const NominalState<double>& est) {
    VecN<double> d;
    d.segment<3>(State::att.idx) = log_so3(truth.C * est.C.transpose());
    d.segment<3>(State::pos.idx) = truth.p - est.p;
    d.segment<3>(State::vel.idx) = truth.v - est.v;
    d.segment<3>(State::bg.idx) = truth.bg - est.bg;
    d.segment<3>(State::ba.idx) = truth.ba - est.ba;
    return d;
}

struct Case {
    NominalState<double> x;
    Vec3<double> f, w;
    double dt;
};

Case swing_case() {
    Case c;
    c.x.C = dcm_from_euler(0.2, -0.5, 1.3);
    c.x.p = Vec3<double>(1.0, 2.0, -0.1);
    c.x.v = Vec3<double>(1.5, -0.3, 0.2);
    c.x.bg = Vec3<double>(0.01, -0.02, 0.005);
    c.x.ba = Vec3<double>(0.05, 0.02, -0.1);
    c.f = Vec3<double>(8.0, -3.0, -15.0);  // a heel strike's specific force, m/s^2
    c.w = Vec3<double>(0.5, 4.0, -1.0);    // a swing's angular rate, rad/s
    c.dt = 1.0 / 400.0;
    return c;
}

}  // namespace

TEST(Jacobian, TransitionMatchesFiniteDifferences) {
    const Case c = swing_case();
    const Vec3<double> g(0, 0, 9.80665);
    NominalState<double> est = c.x;
    const Vec3<double> a_n = mechanize(est, c.f, c.w, c.dt, g);
    const MatN<double> F = ErrorStateEkf<double>::transition(est.C, a_n, c.dt);

    MatN<double> J;
    const double h = 1e-6;
    for (int j = 0; j < State::size; ++j) {
        VecN<double> e = VecN<double>::Zero();
        e(j) = h;
        NominalState<double> xp = perturb(c.x, e), xm = perturb(c.x, -e);
        mechanize(xp, c.f, c.w, c.dt, g);
        mechanize(xm, c.f, c.w, c.dt, g);
        J.col(j) = (difference(xp, est) - difference(xm, est)) / (2 * h);
    }
    // F is first order in dt; what it leaves out (dp<-eps, dv<-dbg, the rotation's Jacobian)
    // is O(dt^2 (|f| + |w|)) ~ 1.3e-4 here, while every term it carries is O(dt) (>= 2.5e-3),
    // so a wrong sign or a missing block cannot pass this bound.
    const double dt = c.dt;
    const double bound = 1.2 * dt * dt * (c.f.norm() + c.w.norm() + 1.0);
    for (int i = 0; i < State::size; ++i)
        for (int j = 0; j < State::size; ++j)
            EXPECT_NEAR(F(i, j), J(i, j), bound) << "F(" << i << "," << j << ")";
    EXPECT_LT(bound, 0.1 * dt);
}

TEST(Jacobian, StructuredPredictEqualsDense) {
    const Case c = swing_case();
    NominalState<double> est = c.x;
    const Vec3<double> a_n = mechanize(est, c.f, c.w, c.dt, Vec3<double>(0, 0, 9.80665));
    NavConfig cfg;
    ErrorStateEkf<double> a, b;
    a.init(cfg);
    // A full, correlated P so every block of the product is exercised.
    Eigen::Matrix<double, 15, 15> L = Eigen::Matrix<double, 15, 15>::Random() * 0.1;
    a.P_mutable() = L * L.transpose() + 0.01 * Eigen::Matrix<double, 15, 15>::Identity();
    b = a;
    for (int k = 0; k < 50; ++k) {
        a.predict(est.C, a_n, c.dt);
        b.predict_dense(est.C, a_n, c.dt);
    }
    EXPECT_LT((a.P() - b.P()).cwiseAbs().maxCoeff(), 1e-12 * b.P().cwiseAbs().maxCoeff());
}

// The measurement rows of the two stance updates against finite differences of what they
// measure through inject(): the ZUPT measures the velocity, h(x) = v; the ZARU the gyro bias,
// h(x) = bg (a still foot's gyro reads it). The filter's own H is read back from the update:
// with P = I and R = r I, a selection H gives dx = H^T z / (1 + r), so (1 + r) dx for z = e_k is
// row k of H. A wrong block, sign or scale fails.
TEST(Jacobian, ZuptAndZaruRowsMatchFiniteDifferences) {
    const Case c = swing_case();
    const double sigma = 0.1, r = sigma * sigma, h = 1e-6;
    enum class Kind { Zupt, Zaru };
    for (const Kind kind : {Kind::Zupt, Kind::Zaru}) {
        Eigen::Matrix<double, 3, 15> H_filter, H_num;
        for (int k = 0; k < 3; ++k) {
            ErrorStateEkf<double> ekf;
            ekf.init(NavConfig{});
            ekf.P_mutable() = MatN<double>::Identity();
            VecN<double> dx = VecN<double>::Zero();
            const Vec3<double> z = Vec3<double>::Unit(k);
            // zupt() takes the velocity estimate and measures 0 - v_est: z = e_k is v_est = -e_k.
            const UpdateStatus st = kind == Kind::Zupt ? ekf.zupt(-z, sigma, dx) : ekf.zaru(z, sigma, dx);
            ASSERT_EQ(st, UpdateStatus::Applied);
            H_filter.row(k) = (1.0 + r) * dx.transpose();
        }
        for (int j = 0; j < State::size; ++j) {
            VecN<double> e = VecN<double>::Zero();
            e(j) = h;
            const NominalState<double> xp = perturb(c.x, e), xm = perturb(c.x, -e);
            H_num.col(j) = kind == Kind::Zupt ? Vec3<double>((xp.v - xm.v) / (2 * h))
                                              : Vec3<double>((xp.bg - xm.bg) / (2 * h));
        }
        EXPECT_LT((H_filter - H_num).cwiseAbs().maxCoeff(), 1e-8) << (kind == Kind::Zupt ? "zupt" : "zaru");
        EXPECT_NEAR(H_num.cwiseAbs().sum(), 3.0, 1e-8);  // three unit entries: a non-trivial H
    }
}

namespace {

// The heading measurement with its offset: psi_mag = atan2(C21, C11) of the perturbed attitude
// (inject: C <- rot(eps) C) + delta. Its Jacobian [yaw_row(C), 1] against central differences,
TEST(Jacobian, HeadingOffsetMeasurementMatchesFiniteDifferences) {
    const Mat3<double> C = dcm_from_euler(0.3, -0.4, 2.0);
    const auto meas = [&](const Vec3<double>& eps, double delta) {
        const Mat3<double> Cp = pade_rotation<double>(eps) * C;
        return std::atan2(Cp(1, 0), Cp(0, 0)) + delta;
    };
    const Eigen::Matrix<double, 1, 3> row = ErrorStateEkf<double>::yaw_row(C);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
        Vec3<double> e = Vec3<double>::Zero();
        e[a] = h;
        const double num = (meas(e, 0.0) - meas(-e, 0.0)) / (2.0 * h);
        EXPECT_NEAR(num, row(0, a), 1e-6) << "axis " << a;
    }
    EXPECT_NEAR((meas(Vec3<double>::Zero(), h) - meas(Vec3<double>::Zero(), -h)) / (2.0 * h), 1.0, 1e-9);
    EXPECT_GT(std::fabs(row(0, 0)) + std::fabs(row(0, 1)), 0.1);  // tilted: the row is not just e3

}

// The offset's filter (HeadingOffsetFilter) against the batch solution of the same linear problem:
// d_k = delta - (c0 + b t_k) + v_k, priors on delta, c0, b, no process noise. A Kalman filter on a
// linear-Gaussian problem is the batch posterior, fix by fix: the estimate and the offset's
// variance must agree to rounding.
TEST(HeadingOffsetFilter, MatchesTheBatchLeastSquaresOfOffsetAndDrift) {
    const double pd = 0.5, pc = 1e-4, pb = 1e-6, r = 0.04;
    HeadingOffsetFilter<double> f;
    f.init(pd, pc, pb);
    std::mt19937 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double delta = 0.3, b = 4e-4;
    Eigen::Matrix3d info = Eigen::Vector3d(1.0 / pd, 1.0 / pc, 1.0 / pb).asDiagonal();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    double t = 0.0;
    for (int k = 0; k < 200; ++k) {
        const double dt = 1.0 + 0.5 * std::fabs(n01(rng));
        t += dt;
        const double d = delta - b * t + std::sqrt(r) * n01(rng);
        f.predict(dt, 0.0, 0.0);
        f.update(d, r);
        const Eigen::RowVector3d h(1.0, -1.0, -t);  // on [delta, c0, b]
        info += h.transpose() * h / r;
        rhs += h.transpose() * d / r;
    }
    const Eigen::Vector3d x = info.ldlt().solve(rhs);
    const Eigen::Matrix3d cov = info.inverse();
    EXPECT_NEAR(f.offset(), x(0), 1e-9);
    EXPECT_NEAR(f.offset_var(), cov(0, 0), 1e-12);
    EXPECT_NEAR(f.offset(), delta, 4.0 * std::sqrt(cov(0, 0)));
    // A drift that grows with time is not an offset: fixes from late in the walk alone (t > 150 s)
    // would have put delta at the mean of d there, delta - b t, about 0.24 off; the filter does not.
    EXPECT_LT(std::fabs(f.offset() - delta), 0.05);
}

}  // namespace
