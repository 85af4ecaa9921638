// The after-the-mission smoother (sim/app/smoother.hpp, issue 23): the RTS pass against a batch
// least-squares solution of the same linearised problem, its reset Jacobian and the position-fix
// Jacobian against finite differences, the navigator's check-in API and the check-in file parser.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

// lcm-gen's static hash cache (checkin_t::getHash) trips GCC's maybe-uninitialized when inlined.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <insole/checkin_t.hpp>

#include "checkins.hpp"
#include "cli.hpp"
#include "insole/nav/navigator.hpp"
#include "insole/synth/walk.hpp"
#include "nav_sample.hpp"
#include "smoother.hpp"

using namespace insole;
using smooth::Mat15;
using smooth::Vec15;
using smooth::Vec3;
using smooth::Mat3;

namespace {

Vec3 log_so3(const Mat3& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.angle() * aa.axis();
}
Mat3 exp_so3(const Vec3& v) {
    const double a = v.norm();
    return a > 0 ? Eigen::AngleAxisd(a, v / a).toRotationMatrix() : Mat3::Identity();
}

// The left attitude error after the navigator's reset: the truth is Exp(e_old) C, the nominal takes
// C <- pade(dx) C (ErrorStateEkf::inject), so e_new = Log(Exp(e_old) pade(dx)^T).
Vec3 reset_exact(const Vec3& e_old, const Vec3& dx) {
    return log_so3(exp_so3(e_old) * nav::pade_rotation<double>(dx).transpose());
}

}  // namespace

TEST(Smoother, ResetJacobianMatchesFiniteDifferences) {
    for (const Vec3& dx : {Vec3(0.02, -0.015, 0.03), Vec3(-0.05, 0.01, 0.002), Vec3(0.0, 0.0, 0.08)}) {
        const Mat3 G = smooth::reset_jacobian(dx);
        Mat3 J;
        const double h = 1e-6;
        for (int i = 0; i < 3; ++i) {  // at e_old = dx: the filter's estimate when it resets
            Vec3 ep = dx, em = dx;
            ep[i] += h;
            em[i] -= h;
            J.col(i) = (reset_exact(ep, dx) - reset_exact(em, dx)) / (2 * h);
        }
        const double bound = 0.2 * dx.squaredNorm() + 1e-8;  // first order in dx: the rest is |dx|^2 / 6
        EXPECT_LT((J - G).cwiseAbs().maxCoeff(), bound) << "dx " << dx.transpose() << "\nnumeric\n" << J << "\nG\n" << G;
        // ... and the half cross product is what it needs: I alone is off by |dx| / 2.
        EXPECT_GT((J - Mat3::Identity()).cwiseAbs().maxCoeff(), 10 * bound);
        // The affine first-order reset maps the old error onto the new one within second order.
        const Vec3 e_old = dx + Vec3(0.004, -0.003, 0.002);
        EXPECT_LT((reset_exact(e_old, dx) - G * (e_old - dx)).norm(), 0.1 * dx.squaredNorm() + 1e-5);
    }
}

TEST(Smoother, PositionFixJacobianMatchesFiniteDifferences) {
    // z = p_true - p_est; p_true = p(inject(x, dx)): d z / d dx must be H = [0 I 0 0 0].
    nav::NominalState<double> x;
    x.C = nav::dcm_from_euler(0.1, -0.2, 0.7);
    x.p = Vec3(3, -2, 0.5);
    x.v = Vec3(0.5, 0.1, -0.2);
    Eigen::Matrix<double, 3, 15> J;
    const double h = 1e-6;
    for (int i = 0; i < 15; ++i) {
        Vec15 dp = Vec15::Zero(), dm = Vec15::Zero();
        dp[i] = h;
        dm[i] = -h;
        nav::NominalState<double> a = x, b = x;
        nav::ErrorStateEkf<double>::inject(a, dp);
        nav::ErrorStateEkf<double>::inject(b, dm);
        J.col(i) = (a.p - b.p) / (2 * h);
    }
    Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
    H.block<3, 3>(0, nav::State::pos.idx).setIdentity();
    EXPECT_LT((J - H).cwiseAbs().maxCoeff(), 1e-8) << J;
}

// The observability-constrained ZUPT: rotating the whole state about the vertical, u = [e_z; J p;
// J v; 0; 0], is invisible to it (H' u = 0, where the navigator's H gives J v) and its reset carries
// u at the nominal before to u at the nominal after (where the navigator's G leaves J dx over).
TEST(Smoother, ConstrainedZuptSeesNoRotationAboutTheVertical) {
    const auto u_at = [](const Vec3& p, const Vec3& v) {
        const Vec3 ez(0, 0, 1);
        Vec15 u = Vec15::Zero();
        u.segment<3>(nav::State::att.idx) = ez;
        u.segment<3>(nav::State::pos.idx) = ez.cross(p);
        u.segment<3>(nav::State::vel.idx) = ez.cross(v);
        return u;
    };
    double worst_h = 0, worst_a = 0, nav_h = 0, nav_a = 0;
    std::srand(7);
    for (int k = 0; k < 100; ++k) {
        const Vec3 p = 50.0 * Vec3::Random(), v = 0.05 * Vec3::Random();
        Vec15 dx = Vec15::Zero();
        dx.segment<3>(nav::State::pos.idx) = 0.01 * Vec3::Random();
        dx.segment<3>(nav::State::vel.idx) = -v + 0.001 * Vec3::Random();  // the ZUPT takes v to ~0
        dx.segment<3>(nav::State::att.idx) = Vec3(1e-3, -1e-3, 0);
        const Vec15 u = u_at(p, v);
        const Vec3 z = -v;  // the ZUPT's innovation
        worst_h = std::max(worst_h, (smooth::constrained_zupt_h(z) * u).norm());
        Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
        H.block<3, 3>(0, nav::State::vel.idx).setIdentity();
        nav_h = std::max(nav_h, (H * u).norm() / v.head<2>().norm());
        const Vec15 after = u_at(p + dx.segment<3>(nav::State::pos.idx), v + dx.segment<3>(nav::State::vel.idx));
        Vec15 moved = smooth::constrained_reset(dx) * u - after;
        moved.segment<3>(nav::State::att.idx).setZero();  // G e_z: the reset's tilt, second order
        worst_a = std::max(worst_a, moved.norm());
        Mat15 G = Mat15::Identity();
        G.block<3, 3>(nav::State::att.idx, nav::State::att.idx) = smooth::reset_jacobian(dx.segment<3>(nav::State::att.idx));
        Vec15 nav_moved = G * u - after;
        nav_moved.segment<3>(nav::State::att.idx).setZero();
        nav_a = std::max(nav_a, nav_moved.norm());
    }
    std::printf("H' u max %.2e (navigator's H: |J v| / |v_h| = %.3f); reset: %.2e (navigator's G: %.2e m)\n", worst_h,
                nav_h, worst_a, nav_a);
    EXPECT_LT(worst_h, 1e-12);
    EXPECT_LT(worst_a, 1e-12);
    EXPECT_GT(nav_h, 0.99) << "the navigator's ZUPT must see the rotation, or this test says nothing";
    EXPECT_GT(nav_a, 1e-3);
}

namespace {

synth::WalkParams walk60() {
    synth::WalkParams p;
    p.seconds = 60.0;
    p.rate_hz = 200.0;
    p.heading_rad = 0.4;
    p.gyro_noise_rad_s = 3e-3;  // noisier than the default so the causal track drifts measurably
    p.accel_noise_m_s2 = 3e-2;
    return p;
}

// A walk of `seconds` and the navigator's config for it.
struct Walk {
    explicit Walk(double seconds) {
        p.seconds = seconds;
        samples = synth::generate_walk(p);
        cfg.initial_yaw_rad = p.heading_rad;  // the foot starts facing the walking direction
    }
    synth::WalkParams p = walk60();
    std::vector<synth::WalkSample> samples;
    nav::NavConfig cfg;
};

// Batch least squares of the linear problem the smoother's record defines: one unknown error state
// per transition slot, x_0 with the prior, x_{j+1} = F_j (A_j x_j + b_j) + w_j, each update z =
// H (A x_j + b) + n where (A, b) compose the resets seen in the slot so far (x <- G (x - dx)). The
// normal equations are block tridiagonal: assembled exactly and solved by block Cholesky
// elimination (dense 15x15 blocks); `dense_check_slots` > 0 also solves that many leading slots'
// truncated problem as one dense system and compares (the block solver's own check).
struct BatchResult {
    std::vector<Vec3> pos_error;  // per output row: the batch's position error estimate
    double block_vs_dense = 0.0;
};

BatchResult batch_solve(const std::vector<smooth::LinearEvent>& ev, std::size_t n_rows, int dense_check_slots) {
    using E = smooth::LinearEvent;
    std::vector<Mat15> D(1, Mat15::Zero()), U;  // diagonal blocks, super-diagonal blocks
    std::vector<Vec15> eta(1, Vec15::Zero());
    struct OutMap {
        std::size_t slot;
        Eigen::Matrix<double, 3, 15> A;
        Vec3 b;
    };
    std::vector<OutMap> outs(n_rows, OutMap{0, Eigen::Matrix<double, 3, 15>::Zero(), Vec3::Zero()});
    std::vector<bool> seen(n_rows, false);
    Mat15 A = Mat15::Identity();
    Vec15 b = Vec15::Zero();
    bool started = false;
    for (const E& e : ev) {
        const std::size_t j = D.size() - 1;
        switch (e.kind) {
        case E::Kind::Init:
            D[0] += e.Q.inverse();
            started = true;
            break;
        case E::Kind::Update: {
            const Eigen::MatrixXd H = e.H.topRows(e.rows);
            const Eigen::MatrixXd M = H * A;
            const Eigen::VectorXd y = e.z.head(e.rows) - H * b;
            const Eigen::VectorXd rinv = e.r.head(e.rows).cwiseInverse();
            D[j] += M.transpose() * rinv.asDiagonal() * M;
            eta[j] += M.transpose() * rinv.asDiagonal() * y;
            if (e.reset) {
                A = (e.G * A).eval();
                b = e.G * (b - e.dx);
            }
            break;
        }
        case E::Kind::Transition: {
            const Mat15 Qi = e.Q.inverse();
            const Mat15 B = e.F * A;
            const Vec15 c = e.F * b;
            D[j] += B.transpose() * Qi * B;
            eta[j] -= B.transpose() * Qi * c;
            U.push_back(-B.transpose() * Qi);
            D.push_back(Qi);
            eta.push_back(Qi * c);
            A.setIdentity();
            b.setZero();
            break;
        }
        case E::Kind::Output:
            if (started) {
                outs[e.row] = OutMap{j, A.middleRows<3>(nav::State::pos.idx), b.segment<3>(nav::State::pos.idx)};
                seen[e.row] = true;
            }
            break;
        }
    }
    const std::size_t T = D.size();
    // Block elimination: D'_j = D_j - U_{j-1}^T D'_{j-1}^-1 U_{j-1}.
    const auto solve_blocks = [&](std::size_t n) {
        std::vector<Eigen::LLT<Mat15>> L(n);
        std::vector<Vec15> e2(n);
        for (std::size_t j = 0; j < n; ++j) {
            Mat15 Dj = D[j];
            Vec15 ej = eta[j];
            if (j > 0) {
                const Mat15 W = L[j - 1].solve(U[j - 1]);  // D'^-1 U
                Dj -= U[j - 1].transpose() * W;
                ej -= W.transpose() * e2[j - 1];
            }
            L[j].compute(Dj);
            EXPECT_EQ(L[j].info(), Eigen::Success) << "slot " << j;
            e2[j] = ej;
        }
        std::vector<Vec15> x(n);
        for (std::size_t j = n; j-- > 0;) {
            Vec15 r = e2[j];
            if (j + 1 < n) r -= U[j] * x[j + 1];
            x[j] = L[j].solve(r);
        }
        return x;
    };
    BatchResult res;
    if (dense_check_slots > 0) {
        const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(dense_check_slots), T);
        Eigen::MatrixXd Lam = Eigen::MatrixXd::Zero(15 * static_cast<Eigen::Index>(n), 15 * static_cast<Eigen::Index>(n));
        Eigen::VectorXd rhs(15 * static_cast<Eigen::Index>(n));
        for (std::size_t j = 0; j < n; ++j) {
            const auto k = 15 * static_cast<Eigen::Index>(j);
            Lam.block<15, 15>(k, k) = D[j];
            rhs.segment<15>(k) = eta[j];
            if (j + 1 < n) {
                Lam.block<15, 15>(k, k + 15) = U[j];
                Lam.block<15, 15>(k + 15, k) = U[j].transpose();
            }
        }
        // The truncated problem's last diagonal block still holds its transition's Q^-1 part only
        // when it is the real end; both solvers see the same truncated matrix either way.
        const Eigen::VectorXd xd = Lam.ldlt().solve(rhs);
        const std::vector<Vec15> xb = solve_blocks(n);
        for (std::size_t j = 0; j < n; ++j)
            res.block_vs_dense = std::max(res.block_vs_dense, (xb[j] - xd.segment<15>(15 * static_cast<Eigen::Index>(j))).cwiseAbs().maxCoeff());
    }
    const std::vector<Vec15> x = solve_blocks(T);
    res.pos_error.assign(n_rows, Vec3::Zero());
    for (std::size_t i = 0; i < n_rows; ++i)
        if (seen[i]) res.pos_error[i] = outs[i].A * x[outs[i].slot] + outs[i].b;
    return res;
}

}  // namespace

// The smoother against a brute-force batch solution of the same linearised problem on a 60 s
// walk, with a check-in in the middle (so the smoothed mean really moves away from the causal one).
// The smoother against the batch least-squares solution of its own linear problem on the 60 s walk
// with a check-in at 30 s; `oc`: the observability-constrained ZUPTs and resets.
static void expect_batch_agreement(bool oc) {
    const synth::WalkParams p = walk60();
    const std::vector<synth::WalkSample> walk = synth::generate_walk(p);
    nav::NavConfig cfg;
    cfg.initial_yaw_rad = p.heading_rad;
    nav::Navigator<double> navi(cfg, p.rate_hz);
    smooth::SmootherOptions opt;
    opt.pos_process_var_m2_s = 1e-6;  // so the batch can invert Q (the navigator's has no position noise)
    opt.chunk_transitions = 1000;     // several chunks: the recomputation is exercised
    opt.observability_constrained = oc;
    smooth::Smoother sm(cfg, opt);
    navi.set_filter_observer(&sm);
    nav::NavOutput<double> out;
    std::vector<Vec3> causal, truth;
    bool checked_in = false;
    for (const auto& s : walk) {
        if (!checked_in && s.imu.t_us >= 30000000) {
            const Vec3 t(s.truth.pos_m[0], s.truth.pos_m[1], s.truth.pos_m[2]);
            ASSERT_TRUE(sm.checkin(t + Vec3(0.3, -0.2, 0.05), Vec3(0.05, 0.05, 0.05)));
            checked_in = true;
        }
        ASSERT_TRUE(navi.process(cli::to_nav_sample<double>(s.imu), out));
        sm.output(out);
        causal.push_back(out.pos);
    }
    std::vector<smooth::LinearEvent> ev;
    sm.decode_all(ev);
    sm.smooth();
    const BatchResult b = batch_solve(ev, sm.rows().size(), 100);
    EXPECT_LT(b.block_vs_dense, 1e-9) << "block elimination against the dense solve of 100 slots";
    double max_diff = 0.0, max_causal = 0.0;
    std::size_t compared = 0;
    for (std::size_t i = 0; i < sm.rows().size(); ++i) {
        const auto& r = sm.rows()[i];
        if (!r.navigating) continue;
        const Vec3 ps(r.p[0], r.p[1], r.p[2]);
        const Vec3 pb = causal[i] + b.pos_error[i];
        max_diff = std::max(max_diff, (ps - pb).norm());
        max_causal = std::max(max_causal, (causal[i] - pb).norm());
        ++compared;
    }
    std::printf("%s: smoother vs batch: max %.3g m over %zu rows; causal vs batch: max %.3f m; %zu transitions\n",
                oc ? "constrained ZUPT" : "navigator form", max_diff, compared, max_causal, sm.transitions());
    EXPECT_GT(compared, 10000u);
    EXPECT_LT(max_diff, 1e-3);
    // Tighter than the issue asks: leaving the reset Jacobian out of the backward pass moves the
    // smoothed track by 2.4e-5 m on this walk (measured), which 1 mm would not see.
    EXPECT_LT(max_diff, 1e-5);
    EXPECT_GT(max_causal, 0.05) << "the problem must move the track, or the agreement says nothing";
}

TEST(Smoother, AgreesWithBatchLeastSquaresWithin1mm) { expect_batch_agreement(false); }

// The same for the constrained form: its rank-2 reset and ZUPT adjoints against the dense H and A
// of decode_all.
TEST(Smoother, ConstrainedAgreesWithBatchLeastSquaresWithin1mm) { expect_batch_agreement(true); }

// The heading fixes re-referred to the final offset (docs/algorithms.md#smoother-offset): each
// tagged fix's innovation moves by (its offset - the final one), its variance by (final - its
// offset variance); an untagged scalar (the height aid's) and the fixes before a reframe stay.
TEST(Smoother, HeadingFixesTakeTheFinalOffsetAndNothingElseMoves) {
    nav::NavConfig cfg;
    smooth::Smoother sm(cfg);
    sm.on_init(Mat15::Identity() * 1e-2);
    const Mat3 I = Mat3::Identity();
    const Vec3 g(0, 0, -9.81);
    Eigen::Matrix<double, 1, 15> yaw = Eigen::Matrix<double, 1, 15>::Zero(), height = yaw;
    yaw(0, nav::State::att.idx + 2) = 1.0;
    height(0, nav::State::pos.idx + 2) = 1.0;
    const Vec15 dx = Vec15::Zero();
    sm.on_predict(I, g, 0.01);
    sm.on_scalar_update(yaw, 0.01, 0.04, dx);  // before the reframe: stays
    sm.heading_fix(0.30, 0.02);
    sm.on_reframe(I, Vec3::Zero(), Vec3::Zero(), 1e-3);
    sm.on_scalar_update(yaw, 0.02, 0.05, dx);
    sm.heading_fix(0.10, 0.01);
    sm.on_predict(I, g, 0.01);
    sm.on_scalar_update(height, 0.003, 1e-4, dx);  // not a heading fix
    EXPECT_THROW(sm.heading_fix(0.0, 0.0), std::logic_error) << "the height aid's update is no heading fix";
    sm.on_scalar_update(yaw, 3.12, 0.02, dx);      // moved past pi: wrapped
    sm.heading_fix(0.10, 0.004);
    EXPECT_EQ(sm.refer_heading_fixes_to(-0.06, 0.001), 2u);
    std::vector<smooth::LinearEvent> ev;
    sm.decode_all(ev);
    std::vector<Vec3> zr;  // (z, r) of every scalar update in order
    for (const auto& e : ev)
        if (e.kind == smooth::LinearEvent::Kind::Update && e.rows == 1) zr.push_back(Vec3(e.z[0], e.r[0], 0));
    ASSERT_EQ(zr.size(), 4u);
    EXPECT_DOUBLE_EQ(zr[0][0], 0.01);
    EXPECT_DOUBLE_EQ(zr[0][1], 0.04);
    EXPECT_NEAR(zr[1][0], 0.02 + 0.10 + 0.06, 1e-15);
    EXPECT_NEAR(zr[1][1], 0.05 + 0.001 - 0.01, 1e-15);
    EXPECT_DOUBLE_EQ(zr[2][0], 0.003);
    EXPECT_DOUBLE_EQ(zr[2][1], 1e-4);
    EXPECT_NEAR(zr[3][0], 3.12 + 0.16 - 2.0 * nav::kPi, 1e-12);
    EXPECT_NEAR(zr[3][1], 0.02 + 0.001 - 0.004, 1e-15);
    smooth::Smoother fresh(cfg);
    EXPECT_THROW(fresh.heading_fix(0.0, 0.0), std::logic_error) << "a heading fix needs its scalar update";
}

// The smoothed sigma is never above the causal filter's (it sees the same data and the future),
// and at the last sample, where both have seen everything, they agree.
TEST(Smoother, SigmaNotAboveTheCausalOneAndEqualAtTheEnd) {
    const Walk w(30.0);
    const auto& walk = w.samples;
    const nav::NavConfig& cfg = w.cfg;
    nav::Navigator<double> navi(cfg, w.p.rate_hz);
    smooth::Smoother sm(cfg);
    navi.set_filter_observer(&sm);
    nav::NavOutput<double> out;
    std::vector<double> causal_sigma_h;
    for (const auto& s : walk) {
        ASSERT_TRUE(navi.process(cli::to_nav_sample<double>(s.imu), out));
        sm.output(out);
        causal_sigma_h.push_back(std::sqrt(out.p_diag[nav::State::pos.idx] + out.p_diag[nav::State::pos.idx + 1]));
    }
    sm.smooth();
    const std::size_t last = sm.rows().size() - 1;
    double worst = 0.0, gain_mid = 0.0;
    for (std::size_t i = 0; i < sm.rows().size(); ++i) {
        if (!sm.rows()[i].navigating) continue;
        worst = std::max(worst, static_cast<double>(sm.rows()[i].sigma_h) / causal_sigma_h[i]);
    }
    gain_mid = static_cast<double>(sm.rows()[last / 2].sigma_h) / causal_sigma_h[last / 2];
    std::printf("smoothed / causal sigma_h: worst %.4f, mid-walk %.4f\n", worst, gain_mid);
    EXPECT_LT(worst, 1.01);
    EXPECT_NEAR(sm.rows()[last].sigma_h, causal_sigma_h[last], 0.05 * causal_sigma_h[last]);
}

TEST(Navigator, PositionFixPullsTheStateAndTheGateRefusesAFarOne) {
    const Walk w(10.0);
    const auto& walk = w.samples;
    nav::Navigator<double> navi(w.cfg, w.p.rate_hz);
    nav::NavOutput<double> out;
    nav::UpdateStatus st;
    EXPECT_FALSE(navi.position_fix(Vec3::Zero(), Vec3::Ones(), 0.0, st)) << "no fix while aligning";
    for (const auto& s : walk) ASSERT_TRUE(navi.process(cli::to_nav_sample<double>(s.imu), out));
    const Vec3 before = navi.state().p;
    const Vec3 target = before + Vec3(1.0, -0.5, 0.2);
    EXPECT_FALSE(navi.position_fix(target, Vec3::Constant(0.01), 11.34, st)) << "1.1 m off against cm sigmas";
    EXPECT_EQ(st, nav::UpdateStatus::RejectedGate);
    EXPECT_EQ(navi.state().p, before);
    // Ungated, it is the Kalman update of the position block: p += P_pp (P_pp + R)^-1 z.
    const Mat3 Ppp = navi.filter().P().block<3, 3>(nav::State::pos.idx, nav::State::pos.idx);
    const Mat3 R = Mat3::Identity() * 1e-4;
    const Vec3 expect = before + Ppp * (Ppp + R).ldlt().solve(target - before);
    ASSERT_TRUE(navi.position_fix(target, Vec3::Constant(0.01), 0.0, st));
    EXPECT_EQ(st, nav::UpdateStatus::Applied);
    EXPECT_LT((navi.state().p - expect).norm(), 1e-9);
    EXPECT_GT((navi.state().p - before).norm(), 0.1);
    const Mat3 Ppp2 = navi.filter().P().block<3, 3>(nav::State::pos.idx, nav::State::pos.idx);
    EXPECT_LT(Ppp2.trace(), 0.8 * Ppp.trace());
}

namespace {
std::string write_tmp(const std::string& name, const std::string& text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
}
}  // namespace

TEST(Checkins, FileParsedAndBadRowsNamed) {
    const std::string h = std::string(cli::kCheckinHeader) + "\n";
    const auto c = cli::load_checkins(write_tmp("ck_ok.csv", "# a comment\n" + h + "0,0,0,0,0.05,0.05,0.1,start\n"
                                                                  "12.5,3,-4,0.2,0.3,0.3,0.5,door floor 2\n"));
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[1].t_us, 12500000);
    EXPECT_EQ(c[1].p_ned, Vec3(3, -4, 0.2));
    EXPECT_EQ(c[1].label, "door floor 2");
    const struct {
        const char* text;
        const char* expect;
    } bad[] = {
        {"t,n,e,d\n", "ck.csv:1: header"},
        {"1,2,3,x,1,1,1,a\n", "ck.csv:2: field down_m: 'x' is not a number"},
        {"1,2,3,4,0,1,1,a\n", "ck.csv:2: field sigma_n_m: must be > 0"},
        {"1,2,3,4,1,1,a\n", "ck.csv:2: 7 fields"},
        {"5,0,0,0,1,1,1,a\n1,0,0,0,1,1,1,b\n", "ck.csv:3: field t_s: before the previous"},
        {"-1,0,0,0,1,1,1,a\n", "ck.csv:2: field t_s"},
        {"1,nan,0,0,1,1,1,a\n", "ck.csv:2: field north_m: not finite"},
    };
    for (const auto& b : bad) {
        const std::string text = std::string(b.text).rfind("t,", 0) == 0 ? b.text : h + b.text;
        const std::string path = write_tmp("ck.csv", text);
        try {
            cli::load_checkins(path);
            ADD_FAILURE() << "accepted: " << b.text;
        } catch (const cli::UsageError& e) {
            EXPECT_NE(std::string(e.what()).find(b.expect), std::string::npos) << e.what();
        }
    }
}

// The live path: an insole.checkin_t encoded and decoded as on INSOLE_CHECKIN, validated, and
// applied to a navigating navigator by the CheckinApplier at the first sample at or after its time.
TEST(Checkins, LcmMessageDecodedAndApplied) {
    insole::checkin_t m;
    m.t_us = 9000000;
    m.wearer_id = 0;
    const double pos[3] = {5.0, 2.0, 0.1}, sig[3] = {0.02, 0.02, 0.05};
    for (int i = 0; i < 3; ++i) {
        m.position[i] = pos[i];
        m.sigma[i] = sig[i];
    }
    m.label = "stair door";
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
    ASSERT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
    insole::checkin_t d;
    ASSERT_GE(d.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
    cli::Checkin c;
    std::string why;
    ASSERT_TRUE(cli::checkin_from_message(d, c, why)) << why;
    EXPECT_EQ(c.label, "stair door");
    insole::checkin_t bad = d;
    bad.sigma[2] = 0.0;
    EXPECT_FALSE(cli::checkin_from_message(bad, c, why));
    EXPECT_NE(why.find("sigma[2] (down)"), std::string::npos) << why;
    ASSERT_TRUE(cli::checkin_from_message(d, c, why));

    const Walk w(10.0);
    nav::Navigator<double> navi(w.cfg, w.p.rate_hz);
    cli::CheckinApplier app;
    app.add(c);
    nav::NavOutput<double> out;
    Vec3 jump = Vec3::Zero(), expect = Vec3::Constant(1e9);
    for (const auto& s : w.samples) {
        const Vec3 before = navi.state().p;
        const Mat3 Ppp = navi.filter().P().block<3, 3>(nav::State::pos.idx, nav::State::pos.idx);
        const std::uint64_t n = app.applied();
        app.before_sample(navi, s.imu.t_us, out.mode == nav::NavMode::Navigating);
        if (app.applied() != n) {
            EXPECT_GE(s.imu.t_us, m.t_us);
            EXPECT_LT(s.imu.t_us, m.t_us + 10000) << "applied at the first sample at or after its time";
            jump = navi.state().p - before;
            const Mat3 R = Vec3(sig[0] * sig[0], sig[1] * sig[1], sig[2] * sig[2]).asDiagonal();
            expect = Ppp * (Ppp + R).ldlt().solve(Vec3(pos[0], pos[1], pos[2]) - before);
        }
        ASSERT_TRUE(navi.process(cli::to_nav_sample<double>(s.imu), out));
    }
    EXPECT_EQ(app.applied(), 1u);
    EXPECT_EQ(app.pending(), 0u);
    // The fix is the Kalman update of the position block with the message's point and sigmas.
    EXPECT_LT((jump - expect).norm(), 1e-9) << jump.transpose() << " expected " << expect.transpose();
    EXPECT_GT(jump.norm(), 0.5);
}
