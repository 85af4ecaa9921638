#include <gtest/gtest.h>
#include "insole/nav/angles.hpp"

#include "insole/nav/ekf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

using namespace insole::nav;

namespace {
MatN<double> random_spd(int seed) {
    std::srand(static_cast<unsigned>(seed));
    const MatN<double> L = MatN<double>::Random() * 0.1;
    return L * L.transpose() + 1e-3 * MatN<double>::Identity();
}

// A direct measurement z = dx[block] + n, n ~ N(0, sigma^2 I), applied the textbook way: gain
// K = P H^T S^-1 and the Joseph form (I - KH) P (I - KH)^T + K R K^T.
struct TextbookUpdate {
    MatN<double> P;
    VecN<double> dx;
};
TextbookUpdate textbook_update(const MatN<double>& P0, StateBlock block, const Vec3<double>& z, double sigma) {
    Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
    H.block<3, 3>(0, block.idx).setIdentity();
    const Mat3<double> R = Mat3<double>::Identity() * sigma * sigma;
    const Eigen::Matrix<double, 15, 3> K = P0 * H.transpose() * (H * P0 * H.transpose() + R).inverse();
    const MatN<double> IKH = MatN<double>::Identity() - K * H;
    return {IKH * P0 * IKH.transpose() + K * R * K.transpose(), K * z};
}
}  // namespace

TEST(Ekf, ZuptEqualsTextbookJosephForm) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    ekf.P_mutable() = random_spd(1);
    const Vec3<double> v(0.02, -0.01, 0.005);
    const TextbookUpdate ref = textbook_update(ekf.P(), State::vel, -v, 0.01);  // measures 0 - v_est
    VecN<double> dx;
    ASSERT_EQ(ekf.zupt(v, 0.01, dx), UpdateStatus::Applied);
    EXPECT_LT((ekf.P() - ref.P).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((dx - ref.dx).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((ekf.P() - ekf.P().transpose()).cwiseAbs().maxCoeff(), 1e-18);
}

// The zero angular-rate update is the same downdate on the gyro-bias rows: z = w_m - b_est.
TEST(Ekf, ZaruEqualsTextbookJosephForm) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    ekf.P_mutable() = random_spd(2);
    const Vec3<double> w(0.002, -0.001, 0.004);
    const TextbookUpdate ref = textbook_update(ekf.P(), State::bg, w, 0.02);
    VecN<double> dx;
    ASSERT_EQ(ekf.zaru(w, 0.02, dx), UpdateStatus::Applied);
    EXPECT_LT((ekf.P() - ref.P).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((dx - ref.dx).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(dx.segment<3>(State::bg.idx).norm(), 1e-4);  // it moved the bias
}

TEST(Ekf, UpdateThatWouldMakeAVarianceNegativeIsRejected) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    // An inconsistent P: a huge velocity/position correlation with a tiny position variance.
    MatN<double> P = MatN<double>::Identity() * 1e-2;
    P(State::pos.idx, State::pos.idx) = 1e-8;
    P(State::pos.idx, State::vel.idx) = P(State::vel.idx, State::pos.idx) = 1.0;
    ekf.P_mutable() = P;
    VecN<double> dx = VecN<double>::Zero();
    EXPECT_EQ(ekf.zupt(Vec3<double>(0.1, 0, 0), 0.01, dx), UpdateStatus::RejectedNegativeVariance);
    EXPECT_EQ(ekf.counters().rejected_negative_variance, 1u);
    EXPECT_EQ(ekf.P(), P);  // untouched
}

TEST(Ekf, VarianceFloorAndCeilingAreEnforcedAndCounted) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    MatN<double> P = MatN<double>::Identity() * 1e-4;
    P(State::bg.idx, State::bg.idx) = -1e-6;        // round-off gone negative: below the floor
    P(State::att.idx + 2, State::att.idx + 2) = 1e3; // above the attitude ceiling
    P(State::att.idx + 2, State::pos.idx) = P(State::pos.idx, State::att.idx + 2) = 0.1;
    ekf.P_mutable() = P;
    ekf.predict(Mat3<double>::Identity(), Vec3<double>(0, 0, -9.8), 0.0025);
    EXPECT_GE(ekf.counters().clamped_floor, 1u);
    EXPECT_GE(ekf.counters().clamped_ceiling, 1u);
    EXPECT_LE(ekf.P()(State::att.idx + 2, State::att.idx + 2), ekf.limits().ceiling[0] * (1 + 1e-12));
    EXPECT_GE(ekf.P()(State::bg.idx, State::bg.idx), ekf.limits().floor[3]);
    // The ceiling is applied as a congruence: still positive definite.
    Eigen::LLT<MatN<double>> llt(ekf.P());
    EXPECT_EQ(llt.info(), Eigen::Success);
}

TEST(Ekf, ScalarUpdateReducesVarianceAlongH) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    ekf.P_mutable() = random_spd(2);
    Eigen::Matrix<double, 1, 15> h = Eigen::Matrix<double, 1, 15>::Zero();
    h(State::att.idx + 2) = 1.0;
    const double before = ekf.P()(State::att.idx + 2, State::att.idx + 2);
    VecN<double> dx;
    ASSERT_EQ(ekf.update_scalar(h, 0.05, 1e-4, dx), UpdateStatus::Applied);
    const double after = ekf.P()(State::att.idx + 2, State::att.idx + 2);
    EXPECT_NEAR(after, before * 1e-4 / (before + 1e-4), 1e-12);
    EXPECT_NEAR(dx(State::att.idx + 2), 0.05 * before / (before + 1e-4), 1e-12);
}

namespace {
// A random rotation (axis-angle, any angle) and a random SPD P with the layout's scales.
Mat3<double> random_rotation(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Vec3<double> axis(u(rng), u(rng), u(rng));
    axis = axis.norm() > 1e-3 ? Vec3<double>(axis.normalized()) : Vec3<double>::UnitZ();
    return Eigen::AngleAxisd(kPi * u(rng), axis).toRotationMatrix();
}

MatN<double> random_spd(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    MatN<double> L;
    for (int i = 0; i < State::size; ++i) {
        for (int j = 0; j < State::size; ++j) L(i, j) = n(rng);
    }
    // Per-state scales (rad, m, m/s, rad/s, m/s^2) so every block is correlated but no variance
    // comes near a floor or ceiling of the filter.
    VecN<double> s;
    s << 0.05, 0.05, 0.1, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1, 0.005, 0.005, 0.005, 0.05, 0.05, 0.05;
    const MatN<double> A = s.asDiagonal() * L * (1.0 / std::sqrt(double(State::size)));
    return A * A.transpose() + 1e-4 * s.cwiseAbs2().asDiagonal().toDenseMatrix();
}

double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& ref) {
    return (a - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
}
}  // namespace

// The block-sparse predict (the default CovariancePredict::Structured) against the dense
// reference type over many random steps: random attitude, specific force and dt each step,
// a fresh random P every 50 steps, the step cross-covariance X carried along.
TEST(Ekf, StructuredPredictEqualsDenseOverRandomSteps) {
    std::mt19937 rng(20261216);
    std::uniform_real_distribution<double> u(-1.0, 1.0), udt(0.001, 0.02);
    ErrorStateEkf<double> s;
    ErrorStateEkf<double, CovariancePredict::Dense> d;
    s.init(NavConfig{});
    d.init(NavConfig{});
    double worst_p = 0.0, worst_x = 0.0;
    int steps = 0;
    for (int block = 0; block < 20; ++block) {
        const MatN<double> P0 = random_spd(rng);
        s.P_mutable() = P0;
        d.P_mutable() = P0;
        const Mat3<double> C0 = random_rotation(rng);
        s.start_step(C0);
        d.start_step(C0);
        for (int k = 0; k < 50; ++k, ++steps) {
            const Mat3<double> C = random_rotation(rng);
            const Vec3<double> a_n(15.0 * u(rng), 15.0 * u(rng), -9.81 + 15.0 * u(rng));
            const double dt = udt(rng);
            s.predict(C, a_n, dt);
            d.predict(C, a_n, dt);
            worst_p = std::max(worst_p, rel_diff(s.P(), d.P()));
            worst_x = std::max(worst_x, rel_diff(s.step_cross(), d.step_cross()));
            // Upper triangle computed, lower mirrored: exactly symmetric after every predict.
            ASSERT_EQ((s.P() - s.P().transpose()).cwiseAbs().maxCoeff(), 0.0) << "step " << steps;
        }
    }
    std::printf("structured vs dense predict over %d random steps: max relative difference P %.2e, X %.2e\n",
                steps, worst_p, worst_x);
    EXPECT_EQ(steps, 1000);
    EXPECT_LT(worst_p, 1e-12);
    EXPECT_LT(worst_x, 1e-12);
    EXPECT_GT(worst_p, 0.0);  // the two are different computations (else the test tests nothing)
    // No clamp fired: the comparison above is of the products alone.
    EXPECT_EQ(s.counters().clamped_floor + s.counters().clamped_ceiling, 0u);
}

// The square-root downdate P - W^T W, W = L^-1 HP (and X - W^T L^-1 HX, dx = W^T L^-1 z)
// against the textbook Joseph form (I - KH) P (I - KH)^T + K R K^T with K = P H^T S^-1, for the
// ZUPT (H = velocity selection) and the scalar update (a general row h), on random P and X.
TEST(Ekf, DowndateUpdatesEqualExplicitJosephForm) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst[2][3] = {};  // [zupt, scalar][P, X, dx]
    for (int trial = 0; trial < 50; ++trial) {
        ErrorStateEkf<double> ekf;
        ekf.init(NavConfig{});
        ekf.P_mutable() = random_spd(rng);
        const Mat3<double> C = random_rotation(rng);
        ekf.start_step(C);
        // A few predicts so X is no longer P G^T of the current P.
        for (int k = 0; k < 10; ++k) ekf.predict(random_rotation(rng), Vec3<double>(3 * u(rng), 3 * u(rng), -9.8), 0.0025);
        for (int kind = 0; kind < 2; ++kind) {
            // The reference is computed in dynamic-size matrices only: a product of a fixed and a
            // dynamic operand instantiates Eigen's product kernels once per shape pair, which made
            // this unit the slowest of the tests to compile.
            const Eigen::MatrixXd P = ekf.P();
            const Eigen::MatrixXd X = ekf.step_cross();
            Eigen::MatrixXd H, R, z;
            VecN<double> dx;
            ErrorStateEkf<double> e = ekf;
            if (kind == 0) {
                const Vec3<double> v(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
                const double sigma = 0.005 + 0.05 * (u(rng) + 1.0);
                H = Eigen::MatrixXd::Zero(3, State::size);
                H.block(0, State::vel.idx, 3, 3).setIdentity();
                R = Eigen::MatrixXd::Identity(3, 3) * sigma * sigma;
                z = -v;
                ASSERT_EQ(e.zupt(v, sigma, dx), UpdateStatus::Applied);
            } else {
                Eigen::Matrix<double, 1, State::size> h;
                for (int i = 0; i < State::size; ++i) h(i) = u(rng);
                h.segment<3>(State::att.idx) = ErrorStateEkf<double>::yaw_row(C);
                const double r = 1e-3 * (u(rng) + 1.5), zz = 0.2 * u(rng);
                H = h;
                R = Eigen::MatrixXd::Constant(1, 1, r);
                z = Eigen::MatrixXd::Constant(1, 1, zz);
                ASSERT_EQ(e.update_scalar(h, zz, r, dx), UpdateStatus::Applied);
            }
            const Eigen::MatrixXd Sm = H * P * H.transpose() + R;
            const Eigen::MatrixXd K = P * H.transpose() * Sm.inverse();
            const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(State::size, State::size) - K * H;
            const Eigen::MatrixXd Pref = IKH * P * IKH.transpose() + K * R * K.transpose();
            const Eigen::MatrixXd Xref = IKH * X;
            const Eigen::MatrixXd dxref = K * z;
            worst[kind][0] = std::max(worst[kind][0], rel_diff(e.P(), Pref));
            worst[kind][1] = std::max(worst[kind][1], rel_diff(e.step_cross(), Xref));
            worst[kind][2] = std::max(worst[kind][2], rel_diff(dx, dxref));
            EXPECT_EQ((e.P() - e.P().transpose()).cwiseAbs().maxCoeff(), 0.0);
            // The update moved P and X by far more than the tolerance (so the check can fail).
            EXPECT_GT(rel_diff(P, Pref), 1e-4);
            EXPECT_GT(rel_diff(X, Xref), 1e-4);
            ekf = e;  // the next kind starts from the updated filter
        }
    }
    std::printf("downdate vs Joseph form over 50 random filters: ZUPT P %.2e X %.2e dx %.2e, scalar P %.2e X %.2e dx %.2e\n",
                worst[0][0], worst[0][1], worst[0][2], worst[1][0], worst[1][1], worst[1][2]);
    for (int kind = 0; kind < 2; ++kind) {
        for (int q = 0; q < 3; ++q) EXPECT_LT(worst[kind][q], 1e-10) << "kind " << kind << " quantity " << q;
    }
}

// The heading set from a measurement (MagConfig::initial_heading_from_mag): the frame-resolved
// blocks turn with the frame, the old yaw knowledge is replaced by the measurement's variance,
// and that variance reaches position and velocity through their lever arms. J is checked against
// a finite difference of the frame rotation itself.
TEST(Ekf, ReframeHeadingTurnsTheFrameAndSpreadsTheYawVariance) {
    ErrorStateEkf<double> ekf;
    ekf.init(NavConfig{});
    MatN<double> P0 = random_spd(3);
    ekf.P_mutable() = P0;
    const double dpsi = 1.1, var = std::pow(20.0 * kPi / 180.0, 2);
    const Mat3<double> R = dcm_from_euler(0.0, 0.0, dpsi);
    const Vec3<double> p(12.0, -5.0, 0.3), v(0.01, 0.02, 0.0);
    ekf.reframe_heading(R, p, v, var, R);
    const MatN<double>& P = ekf.P();
    const int yaw = State::att.idx + 2;
    // The lever arm: d(Rz(d) p)/dd at d = 0, by finite difference.
    const double h = 1e-6;
    const Vec3<double> dp_dpsi = (dcm_from_euler(0.0, 0.0, h) * p - p) / h;
    EXPECT_NEAR(P(yaw, yaw), var, 1e-15);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(P(yaw, State::pos.idx + k), var * dp_dpsi(k), 1e-6 * var * p.norm()) << k;
        EXPECT_NEAR(P(State::pos.idx + k, yaw), P(yaw, State::pos.idx + k), 1e-18);
    }
    // Yaw uncorrelated with the biases: the old correlations were with a guessed heading.
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(P(yaw, State::bg.idx + k), 0.0);
        EXPECT_EQ(P(yaw, State::ba.idx + k), 0.0);
    }
    // Position block: the turned old one plus the lever arm's share.
    const Mat3<double> Ppp = R * P0.block<3, 3>(State::pos.idx, State::pos.idx) * R.transpose() +
                             var * dp_dpsi * dp_dpsi.transpose();
    EXPECT_LT((P.block<3, 3>(State::pos.idx, State::pos.idx) - Ppp).cwiseAbs().maxCoeff(), 1e-6 * var * p.squaredNorm());
    // Biases are body-frame: untouched.
    EXPECT_LT((P.block<6, 6>(State::bg.idx, State::bg.idx) - P0.block<6, 6>(State::bg.idx, State::bg.idx))
                  .cwiseAbs().maxCoeff(), 1e-15);
    Eigen::LLT<MatN<double>> llt(P);
    EXPECT_EQ(llt.info(), Eigen::Success);
}
