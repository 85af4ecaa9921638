// 15-state error-state EKF (ALGORITHMS.md section 2).
//
// Error convention: every error is true - estimate, and C_true = (I + [eps x]) C_est with eps in
// the nav frame. Linearising the mechanization of strapdown.hpp gives, per sample,
//   eps'  = eps - C dt dbg
//   dp'   = dp + dt dv
//   dv'   = dv - [a_n x] dt eps - C dt dba
// (the first-order F; tests/unit/test_jacobian.cpp checks it against finite differences).
// Feedback adds the error to the estimate: C <- R(eps) C, p <- p + dp, ..., b <- b + db.
#pragma once

#include <cmath>

#include "insole/nav/config.hpp"
#include "insole/nav/detmath.hpp"
#include "insole/nav/state_layout.hpp"
#include "insole/nav/strapdown.hpp"
#include "insole/nav/types.hpp"

namespace insole::nav {

template <typename S> using MatN = Eigen::Matrix<S, State::size, State::size>;
template <typename S> using VecN = Eigen::Matrix<S, State::size, 1>;
template <typename S> using StepMat = Eigen::Matrix<S, StepState::size, StepState::size>;
template <typename S> using StepCross = Eigen::Matrix<S, State::size, StepState::size>;

enum class UpdateStatus : std::uint8_t {
    Applied = 0,
    RejectedNegativeVariance = 1,  // the update would have made a variance <= 0: P kept as it was
    RejectedSingular = 2,          // innovation covariance not positive definite
};

struct CovarianceCounters {
    std::uint32_t rejected_negative_variance = 0;
    std::uint32_t rejected_singular = 0;
    std::uint32_t clamped_floor = 0;
    std::uint32_t clamped_ceiling = 0;
    std::uint32_t forced_symmetry = 0;  // symmetrizations that found P asymmetric and fixed it
};

// Per-group variance limits (PX4-style covariance health).
template <typename S> struct VarianceLimits {
    S floor[5];
    S ceiling[5];
};

template <typename S> class ErrorStateEkf {
public:
    void init(const NavConfig& cfg) {
        P_.setZero();
        set_block_variance(State::att, S(cfg.init_att_rp_rad * cfg.init_att_rp_rad));
        P_(State::att.idx + 2, State::att.idx + 2) = S(cfg.init_att_yaw_rad * cfg.init_att_yaw_rad);
        set_block_variance(State::pos, S(cfg.init_pos_m * cfg.init_pos_m));
        set_block_variance(State::vel, S(cfg.init_vel_m_s * cfg.init_vel_m_s));
        set_block_variance(State::bg, S(cfg.init_gyro_bias_rad_s * cfg.init_gyro_bias_rad_s));
        set_block_variance(State::ba, S(cfg.init_accel_bias_m_s2 * cfg.init_accel_bias_m_s2));
        const SensorNoise& n = cfg.noise;
        q_gyro_ = S(n.gyro_noise_rad_s * n.gyro_noise_rad_s);
        q_accel_ = S(n.accel_noise_m_s2 * n.accel_noise_m_s2);
        q_bg_rw_ = S(n.gyro_bias_rw_rad_s2 * n.gyro_bias_rw_rad_s2);
        q_ba_rw_ = S(n.accel_bias_rw_m_s3 * n.accel_bias_rw_m_s3);
        counters_ = CovarianceCounters{};
        dense_predict_ = cfg.dense_covariance_predict;
        X_.setZero();
        S0_.setZero();
    }

    // Step-wise dead reckoning (OpenShoe). A step's error is r = s_k - s_0 with s = G(C) dx =
    // (position error, yaw error). The filter keeps the cross-covariance X = E[dx_k s_0^T] from
    // the step start on, propagated and updated exactly as P (X <- F X, X <- X - K H X), so
    //   cov(r) = G_k P G_k^T + S_0 - G_k X - (G_k X)^T,   S_0 = G_0 P_0 G_0^T.
    // Row of the yaw error on eps: psi = atan2(C21, C11), d psi = yaw_row(C) eps.
    static Eigen::Matrix<S, 1, 3> yaw_row(const Mat3<S>& C) {
        Eigen::Matrix<S, 1, 3> h(S(0), S(0), S(1));
        const S c11 = C(0, 0), c21 = C(1, 0), c31 = C(2, 0);
        const S den = c11 * c11 + c21 * c21;
        if (den > S(1e-6)) {  // away from pitch +-90 deg, where yaw is undefined
            h(0, 0) = -c11 * c31 / den;
            h(0, 1) = -c21 * c31 / den;
        }
        return h;
    }

    // Snapshot at a step start (the stance onset): X = P G_0^T, S_0 = G_0 P G_0^T.
    void start_step(const Mat3<S>& C) {
        const Eigen::Matrix<S, 1, 3> h = yaw_row(C);
        X_ = select_step<State::size>(P_, h).transpose();
        S0_ = select_step<StepState::size>(X_, h);
        S0_ = (S(0.5) * (S0_ + S0_.transpose())).eval();
    }

    // Covariance of the error of (displacement, yaw change) since start_step, NED frame.
    StepMat<S> step_covariance(const Mat3<S>& C) const {
        const Eigen::Matrix<S, 1, 3> h = yaw_row(C);
        const Eigen::Matrix<S, StepState::size, State::size> GP = select_step<State::size>(P_, h);
        const StepMat<S> Pss = select_step<StepState::size>(GP.transpose(), h);
        const StepMat<S> GX = select_step<StepState::size>(X_, h);
        StepMat<S> cov = Pss + S0_ - GX - GX.transpose();
        return S(0.5) * (cov + cov.transpose());
    }

    // The same in the step-start heading frame (OpenShoe's step frame: x along the heading at
    // the step start, y to its right, z down), for d = Rz(psi_0)^T dp_ned. Its error is
    //   dd = Rz(psi_0)^T d(dp) - dpsi_0 [e_z x] d,
    // so a common error of the absolute heading drops out; dpsi_0's cross terms come from X and S_0.
    StepMat<S> step_frame_covariance(const Mat3<S>& C, S psi0, const Vec3<S>& d) const {
        const StepMat<S> cov = step_covariance(C);
        const Eigen::Matrix<S, 1, 3> h = yaw_row(C);
        // cov(r, dpsi_0) = G_k X e_psi - S_0 e_psi
        const int y = StepState::dpsi.idx;
        Eigen::Matrix<S, StepState::size, 1> c0;
        c0.template segment<3>(StepState::dp.idx) = X_.template block<3, 1>(State::pos.idx, y);
        c0(y) = h.dot(X_.template block<3, 1>(State::att.idx, y));
        c0 -= S0_.col(y);
        const S c = detmath::cos(psi0), sn = detmath::sin(psi0);
        // T = [Rz^T 0 -[e_z x] d; 0 0 0 1 0] on (r, dpsi_0), [e_z x] d = (-d_y, d_x, 0).
        Eigen::Matrix<S, StepState::size, StepState::size + 1> T =
            Eigen::Matrix<S, StepState::size, StepState::size + 1>::Zero();
        T.template block<2, 2>(0, 0) << c, sn, -sn, c;
        T(2, 2) = S(1);
        T(y, y) = S(1);
        T(0, StepState::size) = d.y();
        T(1, StepState::size) = -d.x();
        Eigen::Matrix<S, StepState::size + 1, StepState::size + 1> A;
        A.template topLeftCorner<StepState::size, StepState::size>() = cov;
        A.template topRightCorner<StepState::size, 1>() = c0;
        A.template bottomLeftCorner<1, StepState::size>() = c0.transpose();
        A(StepState::size, StepState::size) = S0_(y, y);
        const StepMat<S> out = T * A * T.transpose();
        return S(0.5) * (out + out.transpose());
    }

    const StepCross<S>& step_cross() const { return X_; }

    // First-order discrete transition matrix, dense (reference and tests).
    static MatN<S> transition(const Mat3<S>& C, const Vec3<S>& a_n, S dt) {
        MatN<S> F = MatN<S>::Identity();
        F.template block<3, 3>(State::att.idx, State::bg.idx) = -C * dt;
        F.template block<3, 3>(State::pos.idx, State::vel.idx) = Mat3<S>::Identity() * dt;
        F.template block<3, 3>(State::vel.idx, State::att.idx) = -skew(a_n) * dt;
        F.template block<3, 3>(State::vel.idx, State::ba.idx) = -C * dt;
        return F;
    }

    // Discrete process noise: gyro/accel white noise given as per-sample std, integrated over
    // one sample; bias random walks as densities.
    VecN<S> process_noise_diag(S dt) const {
        VecN<S> q;
        const S dt2 = dt * dt;
        q.template segment<3>(State::att.idx).setConstant(q_gyro_ * dt2);
        q.template segment<3>(State::pos.idx).setZero();
        q.template segment<3>(State::vel.idx).setConstant(q_accel_ * dt2);
        q.template segment<3>(State::bg.idx).setConstant(q_bg_rw_ * dt);
        q.template segment<3>(State::ba.idx).setConstant(q_ba_rw_ * dt);
        return q;
    }

    // P <- F P F^T + Q, exploiting F = I + sparse blocks, in place (no 15x15 temporary).
    // Row blocks first (F P), then column blocks ((F P) F^T); within each pass the order
    // pos, vel, att reads every source block before it is overwritten.
    void predict(const Mat3<S>& C, const Vec3<S>& a_n, S dt) {
        if (dense_predict_) {  // the benchmark's reference build; one well-predicted branch
            predict_dense(C, a_n, dt);
            return;
        }
        const Mat3<S> B = -C * dt;             // eps<-dbg and dv<-dba
        const Mat3<S> A = -skew(a_n) * dt;     // dv<-eps
        const int p = State::pos.idx, v = State::vel.idx, e = State::att.idx,
                  g = State::bg.idx, a = State::ba.idx;
        // lazyProduct: these 3x3-by-3x15 products are far too small for Eigen's blocked GEMM.
        P_.template middleRows<3>(p) += dt * P_.template middleRows<3>(v);
        P_.template middleRows<3>(v) += A.lazyProduct(P_.template middleRows<3>(e)) +
                                        B.lazyProduct(P_.template middleRows<3>(a));
        P_.template middleRows<3>(e) += B.lazyProduct(P_.template middleRows<3>(g));
        X_.template middleRows<3>(p) += dt * X_.template middleRows<3>(v);  // X <- F X, same order
        X_.template middleRows<3>(v) += A.lazyProduct(X_.template middleRows<3>(e)) +
                                        B.lazyProduct(X_.template middleRows<3>(a));
        X_.template middleRows<3>(e) += B.lazyProduct(X_.template middleRows<3>(g));
        P_.template middleCols<3>(p) += dt * P_.template middleCols<3>(v);
        P_.template middleCols<3>(v) += P_.template middleCols<3>(e).lazyProduct(A.transpose()) +
                                        P_.template middleCols<3>(a).lazyProduct(B.transpose());
        P_.template middleCols<3>(e) += P_.template middleCols<3>(g).lazyProduct(B.transpose());
        add_process_noise(dt);
        // The block product is symmetric only up to round-off; every update re-symmetrizes, and
        // so does every kSymmetrizeEvery-th predict, for long stretches without an update.
        if (++predicts_since_symmetrize_ >= kSymmetrizeEvery) {
            symmetrize();
        }
        clamp();
    }

    // Reference: the same step with a dense F (for tests and the dense benchmark).
    void predict_dense(const Mat3<S>& C, const Vec3<S>& a_n, S dt) {
        // Coefficient-wise products (the naive triple loop): Eigen's blocked GEMM would pull a
        // heap fallback into the firmware, which must link no allocator.
        const MatN<S> F = transition(C, a_n, dt);
        const MatN<S> FP = F.lazyProduct(P_);
        MatN<S> Pn = FP.lazyProduct(F.transpose());
        Pn.diagonal() += process_noise_diag(dt);
        P_ = Pn;
        const StepCross<S> FX = F.lazyProduct(X_);
        X_ = FX;
        symmetrize();
        clamp();
    }

    // Zero-velocity update: measurement 0 of the true velocity, so z = 0 - v_est = dv and
    // H = [0 0 I 0 0]. Joseph form, written out for a selection H:
    //   P+ = P - K HP - (K HP)^T + K S K^T,   K^T = S^-1 HP  (solved, not inverted).
    UpdateStatus zupt(const Vec3<S>& v_est, S sigma_v, VecN<S>& dx) {
        const Eigen::Matrix<S, 3, State::size> HP = P_.template middleRows<3>(State::vel.idx);
        Mat3<S> Sm = HP.template middleCols<3>(State::vel.idx);
        Sm.diagonal().array() += sigma_v * sigma_v;
        Eigen::Matrix<S, 3, State::size> Kt;
        if (!cholesky_solve3(Sm, HP, Kt)) {
            ++counters_.rejected_singular;
            return UpdateStatus::RejectedSingular;
        }
        const Vec3<S> z = -v_est;
        const Eigen::Matrix<S, 3, StepState::size> HX = X_.template middleRows<3>(State::vel.idx);
        return commit(Kt, HP, Sm, z, dx, HX);
    }

    // Scalar update with a general measurement row h (heading aid, magnetic issue).
    UpdateStatus update_scalar(const Eigen::Matrix<S, 1, State::size>& h, S z, S r, VecN<S>& dx) {
        const Eigen::Matrix<S, 1, State::size> HP = h * P_;
        Eigen::Matrix<S, 1, 1> Sm;
        Sm(0, 0) = HP.dot(h) + r;
        if (!(Sm(0, 0) > S(0))) {
            ++counters_.rejected_singular;
            return UpdateStatus::RejectedSingular;
        }
        const Eigen::Matrix<S, 1, State::size> Kt = HP / Sm(0, 0);
        Eigen::Matrix<S, 1, 1> zz;
        zz(0, 0) = z;
        const Eigen::Matrix<S, 1, StepState::size> HX = h * X_;
        return commit(Kt, HP, Sm, zz, dx, HX);
    }

    // Apply an error estimate to the nominal state (feedback); the error state is then zero.
    static void inject(NominalState<S>& x, const VecN<S>& dx) {
        x.C = pade_rotation<S>(dx.template segment<3>(State::att.idx)) * x.C;
        x.p += dx.template segment<3>(State::pos.idx);
        x.v += dx.template segment<3>(State::vel.idx);
        x.bg += dx.template segment<3>(State::bg.idx);
        x.ba += dx.template segment<3>(State::ba.idx);
    }

    const MatN<S>& P() const { return P_; }
    MatN<S>& P_mutable() { return P_; }  // tests force covariance events through this
    const CovarianceCounters& counters() const { return counters_; }
    VarianceLimits<S>& limits() { return limits_; }

private:
    // G M for the step selection G = [pos rows; yaw_row on the attitude rows].
    template <int N>
    static Eigen::Matrix<S, StepState::size, N> select_step(const Eigen::Matrix<S, State::size, N>& M,
                                                            const Eigen::Matrix<S, 1, 3>& h) {
        Eigen::Matrix<S, StepState::size, N> out;
        out.template middleRows<3>(StepState::dp.idx) = M.template middleRows<3>(State::pos.idx);
        out.row(StepState::dpsi.idx) = h.lazyProduct(M.template middleRows<3>(State::att.idx));
        return out;
    }

    void set_block_variance(StateBlock b, S var) {
        P_.block(b.idx, b.idx, b.dof, b.dof).diagonal().setConstant(var);
    }

    template <int M>
    UpdateStatus commit(const Eigen::Matrix<S, M, State::size>& Kt,
                        const Eigen::Matrix<S, M, State::size>& HP,
                        const Eigen::Matrix<S, M, M>& Sm, const Eigen::Matrix<S, M, 1>& z,
                        VecN<S>& dx, const Eigen::Matrix<S, M, StepState::size>& HX) {
        // Joseph form P - K HP - (K HP)^T + K S K^T, computed on the upper triangle only and
        // mirrored, which also makes the result exactly symmetric.
        const Eigen::Matrix<S, M, State::size> SKt = Sm.lazyProduct(Kt);
        MatN<S>& Pn = scratch_;
        for (int i = 0; i < State::size; ++i) {
            for (int j = i; j < State::size; ++j) {
                S acc = P_(i, j);
                for (int m = 0; m < M; ++m) {
                    acc += Kt(m, i) * (SKt(m, j) - HP(m, j)) - Kt(m, j) * HP(m, i);
                }
                Pn(i, j) = acc;
            }
            if (!(Pn(i, i) > S(0))) {
                ++counters_.rejected_negative_variance;
                return UpdateStatus::RejectedNegativeVariance;
            }
        }
        for (int i = 0; i < State::size; ++i) {
            for (int j = i; j < State::size; ++j) {
                P_(i, j) = Pn(i, j);
                P_(j, i) = Pn(i, j);
            }
        }
        X_ -= Kt.transpose().lazyProduct(HX);  // the step cross-covariance sees the same update
        predicts_since_symmetrize_ = 0;
        clamp();
        dx = Kt.transpose() * z;
        return UpdateStatus::Applied;
    }

    // X = S^-1 B for a symmetric positive definite 3x3 S by Cholesky (S = L L^T), forward and
    // back substitution column by column. False when S is not positive definite.
    static bool cholesky_solve3(const Mat3<S>& Sm, const Eigen::Matrix<S, 3, State::size>& Bm,
                                Eigen::Matrix<S, 3, State::size>& X) {
        using std::sqrt;
        const S l00sq = Sm(0, 0);
        if (!(l00sq > S(0))) return false;
        const S l00 = sqrt(l00sq);
        const S l10 = Sm(1, 0) / l00, l20 = Sm(2, 0) / l00;
        const S l11sq = Sm(1, 1) - l10 * l10;
        if (!(l11sq > S(0))) return false;
        const S l11 = sqrt(l11sq);
        const S l21 = (Sm(2, 1) - l20 * l10) / l11;
        const S l22sq = Sm(2, 2) - l20 * l20 - l21 * l21;
        if (!(l22sq > S(0))) return false;
        const S l22 = sqrt(l22sq);
        for (int j = 0; j < State::size; ++j) {
            const S y0 = Bm(0, j) / l00;
            const S y1 = (Bm(1, j) - l10 * y0) / l11;
            const S y2 = (Bm(2, j) - l20 * y0 - l21 * y1) / l22;
            const S x2 = y2 / l22;
            const S x1 = (y1 - l21 * x2) / l11;
            X(0, j) = (y0 - l10 * x1 - l20 * x2) / l00;
            X(1, j) = x1;
            X(2, j) = x2;
        }
        return true;
    }

    void add_process_noise(S dt) {
        const S dt2 = dt * dt;
        const S per_group[5] = {q_gyro_ * dt2, S(0), q_accel_ * dt2, q_bg_rw_ * dt, q_ba_rw_ * dt};
        for (int g = 0; g < 5; ++g) {
            const StateBlock b = State::all[g];
            for (int i = b.idx; i < b.idx + b.dof; ++i) P_(i, i) += per_group[g];
        }
    }

    void symmetrize() {
        bool asymmetric = false;
        for (int i = 0; i < State::size; ++i) {
            for (int j = i + 1; j < State::size; ++j) {
                asymmetric = asymmetric || P_(i, j) != P_(j, i);
                const S m = S(0.5) * (P_(i, j) + P_(j, i));
                P_(i, j) = m;
                P_(j, i) = m;
            }
        }
        if (asymmetric) ++counters_.forced_symmetry;
        predicts_since_symmetrize_ = 0;
    }

    void clamp() {
        for (int g = 0; g < 5; ++g) {
            const StateBlock b = State::all[g];
            for (int i = b.idx; i < b.idx + b.dof; ++i) {
                if (P_(i, i) < limits_.floor[g]) {
                    // Its correlations are as untrustworthy as the variance: drop them, so the
                    // raised variance cannot leave P indefinite.
                    P_.row(i).setZero();
                    P_.col(i).setZero();
                    X_.row(i).setZero();
                    P_(i, i) = limits_.floor[g];
                    ++counters_.clamped_floor;
                } else if (P_(i, i) > limits_.ceiling[g]) {
                    // Scale row and column: a congruence, so P stays positive semi-definite.
                    using std::sqrt;
                    const S s = sqrt(limits_.ceiling[g] / P_(i, i));
                    P_.row(i) *= s;
                    P_.col(i) *= s;
                    X_.row(i) *= s;
                    ++counters_.clamped_ceiling;
                }
            }
        }
    }

    static constexpr int kSymmetrizeEvery = 32;
    MatN<S> P_ = MatN<S>::Identity();
    MatN<S> scratch_ = MatN<S>::Zero();  // candidate P of an update, kept to spare the stack
    StepCross<S> X_ = StepCross<S>::Zero();  // E[dx s_0^T] since the step start
    StepMat<S> S0_ = StepMat<S>::Zero();     // cov(s_0)
    int predicts_since_symmetrize_ = 0;
    bool dense_predict_ = false;
    S q_gyro_ = S(0), q_accel_ = S(0), q_bg_rw_ = S(0), q_ba_rw_ = S(0);
    CovarianceCounters counters_{};
    // Floors keep float round-off from driving a variance to zero; ceilings keep an
    // unobservable state (yaw, gyro-z bias) from growing without bound.
    VarianceLimits<S> limits_{
        {S(1e-12), S(1e-12), S(1e-12), S(1e-14), S(1e-12)},
        {S(10.0), S(1e8), S(1e4), S(0.25), S(25.0)}};
};

}  // namespace insole::nav
