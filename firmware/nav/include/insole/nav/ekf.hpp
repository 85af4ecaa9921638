// 15-state error-state EKF (docs/algorithms.md#ekf).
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
    RejectedGate = 3,              // a gated update (position_fix) whose innovation failed the gate
};

struct CovarianceCounters {
    std::uint32_t rejected_negative_variance = 0;
    std::uint32_t rejected_singular = 0;
    std::uint32_t clamped_floor = 0;
    std::uint32_t clamped_ceiling = 0;
    // Checks that found P asymmetric and forced it symmetric. predict, the updates and the clamps
    // keep P exactly symmetric (upper triangle computed, lower mirrored), so this counts only
    // asymmetry written from outside through P_mutable() (checked at the next predict, update or
    // step start). The CovariancePredict::Dense reference also counts its own round-off.
    std::uint32_t forced_symmetry = 0;
};

// What the filter did, for an after-the-fact smoother on the host (sim/app/smoother.hpp): told
// every covariance step with the numbers that define it, so a fixed-interval smoother can rebuild
// the same linearised problem. Null by default (the board never sets one): one pointer test per
// predict and per applied update. Updates are reported only when applied; every applied update's dx
// is then injected into the nominal state by the caller (the error-state reset).
// The smoother's tap exists on the host only: the board never smooths, and a pointer test on
// every predict and update is a few instructions a frame of its budget (docs/firmware.md).
#if defined(__arm__) && !defined(INSOLE_EKF_OBSERVER)
inline constexpr bool kEkfObserver = false;
#else
inline constexpr bool kEkfObserver = true;
#endif

template <typename S> class EkfObserver {
public:
    // The prior of the error state when navigation starts.
    virtual void on_init(const MatN<S>& P0) = 0;
    // One predict: F = transition(C, a_n, dt), Q = diag(process_noise_diag(dt)).
    virtual void on_predict(const Mat3<S>& C, const Vec3<S>& a_n, S dt) = 0;
    // Direct measurement z = dx[b] + n of one 3-dof block, n ~ N(0, diag(var)), and the dx applied.
    virtual void on_block_update(StateBlock b, const Vec3<S>& z, const Vec3<S>& var, const VecN<S>& dx) = 0;
    // Scalar measurement z = h dx + n, n ~ N(0, r), and the dx applied.
    virtual void on_scalar_update(const Eigen::Matrix<S, 1, State::size>& h, S z, S r, const VecN<S>& dx) = 0;
    // reframe_heading(R, p, v, var_yaw, C) (see there).
    virtual void on_reframe(const Mat3<S>& R, const Vec3<S>& p, const Vec3<S>& v, S var_yaw) = 0;

protected:
    ~EkfObserver() = default;
};

// Per-group variance limits (PX4-style covariance health).
template <typename S> struct VarianceLimits {
    S floor[5];
    S ceiling[5];
};

// How ErrorStateEkf::predict propagates P: block-sparse in place (every product build), or the
// naive dense F P F^T (the benchmark's reference, insole bench), fixed at compile time.
enum class CovariancePredict : std::uint8_t { Structured = 0, Dense = 1 };

template <typename S, CovariancePredict Policy = CovariancePredict::Structured> class ErrorStateEkf {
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
        outside_write_ = false;
        X_.setZero();
        S0_.setZero();
        if (kEkfObserver && observer_) observer_->on_init(P_);
    }

    // The smoother's tap (EkfObserver); kept across init(). Null: nothing is reported.
    void set_observer(EkfObserver<S>* o) { observer_ = o; }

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
        if (outside_write_) symmetrize();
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

    // P <- F P F^T + Q: the block-sparse predict, or with CovariancePredict::Dense (the
    // benchmark's reference type) the dense one; chosen at compile time, no branch per sample.
    void predict(const Mat3<S>& C, const Vec3<S>& a_n, S dt) {
        if (kEkfObserver && observer_) observer_->on_predict(C, a_n, dt);
        if constexpr (Policy == CovariancePredict::Dense) {
            predict_dense(C, a_n, dt);
        } else {
            predict_structured(C, a_n, dt);
        }
    }

    // F = I + sparse blocks, in place (no 15x15 temporary). Rows first (M = F P), column by
    // column; then the columns of M F^T on the upper triangle only, mirrored, so P leaves every
    // predict exactly symmetric. Within each pass the order pos, vel, att reads every source
    // block before it is overwritten. A = -[a_n x] dt is applied as the skew matrix it is.
    void predict_structured(const Mat3<S>& C, const Vec3<S>& a_n, S dt) {
        // Only a write through P_mutable() can make P asymmetric; the first pass reads whole
        // columns, the second the upper triangle, so an asymmetric input is averaged first.
        if (outside_write_) symmetrize();
        static_assert(State::att.idx < State::vel.idx && State::pos.idx < State::vel.idx &&
                          State::bg.idx > State::vel.idx && State::ba.idx > State::vel.idx,
                      "the mirror below takes att, pos, vel as the first nine states");
        const Mat3<S> B = -C * dt;  // eps<-dbg and dv<-dba
        const Vec3<S> ad = a_n * dt;
        const int p = State::pos.idx, v = State::vel.idx, e = State::att.idx,
                  g = State::bg.idx, a = State::ba.idx;
        // M = F P, column by column (a column of F P needs only the same column of P).
        for (int c = 0; c < State::size; ++c) propagate_rows(P_, c, B, ad, dt);
        for (int c = 0; c < StepState::size; ++c) propagate_rows(X_, c, B, ad, dt);  // X <- F X
        // P+ = M F^T, upper triangle. Column block pos reads vel, vel reads att and ba, att
        // reads bg: each before its own update.
        for (int k = 0; k < 3; ++k) {
            for (int i = 0; i <= p + k; ++i) P_(i, p + k) += dt * P_(i, v + k);
        }
        for (int k = 0; k < 3; ++k) {
            for (int i = 0; i <= v + k; ++i) {
                P_(i, v + k) += skew_row(ad, k, P_(i, e), P_(i, e + 1), P_(i, e + 2)) +
                                B(k, 0) * P_(i, a) + B(k, 1) * P_(i, a + 1) + B(k, 2) * P_(i, a + 2);
            }
        }
        for (int k = 0; k < 3; ++k) {
            for (int i = 0; i <= e + k; ++i) {
                P_(i, e + k) += B(k, 0) * P_(i, g) + B(k, 1) * P_(i, g + 1) + B(k, 2) * P_(i, g + 2);
            }
        }
        // Mirror: the lower triangle of the changed columns (att, pos, vel) from the upper one.
        for (int j = 0; j < v + 3; ++j) {
            for (int i = j + 1; i < State::size; ++i) P_(i, j) = P_(j, i);
        }
        add_process_noise(dt);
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
    // H = [0 0 I 0 0], S = P_vv + sigma^2 I = L L^T (Cholesky). With the optimal gain
    // K = P H^T S^-1 the Joseph form (I - KH) P (I - KH)^T + K R K^T equals
    //   P+ = P - W^T W,   W = L^-1 HP,   K = W^T L^-1,
    // a symmetric rank-3 downdate of P that needs only HP = P's velocity rows: no gain matrix,
    // no 15x15x15 product, exactly symmetric (upper triangle computed and mirrored).
    UpdateStatus zupt(const Vec3<S>& v_est, S sigma_v, VecN<S>& dx) {
        const S var = sigma_v * sigma_v;
        return update_block3(State::vel, Vec3<S>(-v_est), Vec3<S>(var, var, var), dx);
    }

    // The same with the vertical axis's std sigma_z (sigma_v: the plain ZUPT; large on a lift ride,
    // where the foot is at rest in the cabin, which moves vertically; HeightAid).
    UpdateStatus zupt_horizontal(const Vec3<S>& v_est, S sigma_v, S sigma_z, VecN<S>& dx) {
        const S var = sigma_v * sigma_v;
        return update_block3(State::vel, Vec3<S>(-v_est), Vec3<S>(var, var, sigma_z * sigma_z), dx);
    }

    // Position fix (a check-in at a known point, docs/algorithms.md#check-ins): a measurement of
    // the true position p_m with per-axis std sigma, z = p_m - p_est = dp, H = [0 I 0 0 0] (the
    // Jacobian of the position through inject(); tests/unit/test_smoother.cpp checks it). With
    // gate_chi2 > 0 the update is refused (RejectedGate, P untouched) when z^T S^-1 z > gate_chi2,
    // S = P_pp + diag(sigma^2) (chi2 with 3 degrees of freedom: 11.34 is 99 %); <= 0: no gate.
    UpdateStatus position_fix(const Vec3<S>& p_measured, const Vec3<S>& p_est, const Vec3<S>& sigma, S gate_chi2,
                              VecN<S>& dx) {
        return update_block3(State::pos, p_measured - p_est, sigma.cwiseProduct(sigma), dx, gate_chi2);
    }

    // Zero angular-rate update: a still foot's gyro reads its bias, w_m = b + n, so with the
    // estimate b_est, z = w_m - b_est = db and H = [0 0 0 I 0]: the same downdate as the ZUPT,
    // on the gyro-bias rows.
    UpdateStatus zaru(const Vec3<S>& w_corrected, S sigma_w, VecN<S>& dx) {
        const S var = sigma_w * sigma_w;
        return update_block3(State::bg, w_corrected, Vec3<S>(var, var, var), dx);
    }

    // Scalar update with a general measurement row h (heading aid, magnetic issue): the same
    // downdate with L = sqrt(h P h^T + r).
    UpdateStatus update_scalar(const Eigen::Matrix<S, 1, State::size>& h, S z, S r, VecN<S>& dx) {
        if (outside_write_) symmetrize();
        const Eigen::Matrix<S, 1, State::size> HP = h.lazyProduct(P_);
        const S s = HP.dot(h) + r;
        if (!(s > S(0))) {
            ++counters_.rejected_singular;
            return UpdateStatus::RejectedSingular;
        }
        using std::sqrt;
        const S inv_l = S(1) / sqrt(s);
        const Eigen::Matrix<S, 1, State::size> W = HP * inv_l;
        Eigen::Matrix<S, 1, 1> Lz;
        Lz(0, 0) = z * inv_l;
        const Eigen::Matrix<S, 1, StepState::size> LX = h.lazyProduct(X_) * inv_l;
        const UpdateStatus st = commit(W, Lz, LX, dx);
        if (kEkfObserver && st == UpdateStatus::Applied && observer_) observer_->on_scalar_update(h, z, r, dx);
        return st;
    }

    // The navigation frame was turned by R = Rz(dpsi) about the vertical because the heading was
    // set from a measurement (the first quasi-static magnetic stance) instead of being known at
    // the start. The frame-resolved error blocks (attitude, position, velocity) turn with it. What
    // the filter knew of the yaw (nothing: the start heading was a guess) is replaced by the
    // measurement's variance var_yaw. Through the lever arms of the re-framed position p and
    // velocity v, that variance is also position and velocity uncertainty:
    // dx = T dx_old + J dpsi, J = [e3; e3 x p; e3 x v; 0; 0]. The step cross-covariance restarts.
    void reframe_heading(const Mat3<S>& R, const Vec3<S>& p, const Vec3<S>& v, S var_yaw, const Mat3<S>& C) {
        if (outside_write_) symmetrize();
        if (kEkfObserver && observer_) observer_->on_reframe(R, p, v, var_yaw);
        // P <- T P T^T, T = diag(R, R, R, I, I), a block of rows then of columns at a time (no
        // 15x15 temporaries: this runs on the board's stack).
        for (const StateBlock b : {State::att, State::pos, State::vel}) {
            const Eigen::Matrix<S, 3, State::size> rows = R.lazyProduct(P_.template middleRows<3>(b.idx));
            P_.template middleRows<3>(b.idx) = rows;
        }
        for (const StateBlock b : {State::att, State::pos, State::vel}) {
            const Eigen::Matrix<S, State::size, 3> cols = P_.template middleCols<3>(b.idx).lazyProduct(R.transpose());
            P_.template middleCols<3>(b.idx) = cols;
        }
        const int yaw = State::att.idx + 2;  // eps_z: the yaw error of a level foot
        P_.row(yaw).setZero();
        P_.col(yaw).setZero();
        // J's non-zero entries: yaw 1, position e3 x p = (-p_y, p_x, 0), velocity e3 x v.
        const int idx[5] = {yaw, State::pos.idx, State::pos.idx + 1, State::vel.idx, State::vel.idx + 1};
        const S J[5] = {S(1), -p.y(), p.x(), -v.y(), v.x()};
        for (int i = 0; i < 5; ++i)
            for (int j = 0; j < 5; ++j) P_(idx[i], idx[j]) += var_yaw * J[i] * J[j];
        average_halves();  // the row-then-column rotation rounds (i, j) and (j, i) differently
        clamp();
        start_step(C);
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
    // The gyro-bias variances of a block-diagonal P (right after init(): a start that was not
    // still starts from the alignment's posterior). Diagonal only, so P stays symmetric.
    void set_gyro_bias_variance(const Vec3<S>& var) {
        for (int i = 0; i < State::bg.dof; ++i) P_(State::bg.idx + i, State::bg.idx + i) = var(i);
    }
    // Tests force covariance events through this. P is checked for symmetry (and counted in
    // forced_symmetry) at the next predict, update or start_step; do not keep the reference.
    MatN<S>& P_mutable() {
        outside_write_ = true;
        return P_;
    }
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

    // Row k of A x for A = -[ad x]: (ad_z x1 - ad_y x2, ad_x x2 - ad_z x0, ad_y x0 - ad_x x1).
    static S skew_row(const Vec3<S>& ad, int k, S x0, S x1, S x2) {
        if (k == 0) return ad.z() * x1 - ad.y() * x2;
        if (k == 1) return ad.x() * x2 - ad.z() * x0;
        return ad.y() * x0 - ad.x() * x1;
    }

    // Column c of M <- F M for the rows F changes: pos += dt vel, vel += A att + B ba,
    // att += B bg (in this order, so each reads its sources before they change).
    template <int N>
    static void propagate_rows(Eigen::Matrix<S, State::size, N>& M, int c, const Mat3<S>& B,
                               const Vec3<S>& ad, S dt) {
        const int p = State::pos.idx, v = State::vel.idx, e = State::att.idx,
                  g = State::bg.idx, a = State::ba.idx;
        for (int k = 0; k < 3; ++k) M(p + k, c) += dt * M(v + k, c);
        const S e0 = M(e, c), e1 = M(e + 1, c), e2 = M(e + 2, c);
        const S a0 = M(a, c), a1 = M(a + 1, c), a2 = M(a + 2, c);
        for (int k = 0; k < 3; ++k) {
            M(v + k, c) += skew_row(ad, k, e0, e1, e2) + B(k, 0) * a0 + B(k, 1) * a1 + B(k, 2) * a2;
        }
        const S g0 = M(g, c), g1 = M(g + 1, c), g2 = M(g + 2, c);
        for (int k = 0; k < 3; ++k) M(e + k, c) += B(k, 0) * g0 + B(k, 1) * g1 + B(k, 2) * g2;
    }

    // Direct measurement z = dx[b] + n of one 3-dof block, n ~ N(0, diag(var)): S = P_bb +
    // diag(var) = L L^T, W = L^-1 (P's rows of the block), committed as a rank-3 downdate. With
    // gate_chi2 > 0 it is refused (RejectedGate, P untouched) when z^T S^-1 z = |Lz|^2 > gate_chi2.
    UpdateStatus update_block3(StateBlock b, const Vec3<S>& z, const Vec3<S>& var, VecN<S>& dx,
                               S gate_chi2 = S(0)) {
        if (outside_write_) symmetrize();
        const int r = b.idx;
        Mat3<S> Sm = P_.template block<3, 3>(r, r);
        Sm.diagonal() += var;
        Cholesky3 L;
        if (!L.factor(Sm)) {
            ++counters_.rejected_singular;
            return UpdateStatus::RejectedSingular;
        }
        const Vec3<S> Lz = L.forward(z);
        if (gate_chi2 > S(0) && !(Lz.squaredNorm() <= gate_chi2)) return UpdateStatus::RejectedGate;
        Eigen::Matrix<S, 3, State::size> W;
        for (int j = 0; j < State::size; ++j) {
            W.col(j) = L.forward(Vec3<S>(P_(r, j), P_(r + 1, j), P_(r + 2, j)));
        }
        Eigen::Matrix<S, 3, StepState::size> LX;
        for (int j = 0; j < StepState::size; ++j) {
            LX.col(j) = L.forward(Vec3<S>(X_(r, j), X_(r + 1, j), X_(r + 2, j)));
        }
        const UpdateStatus st = commit(W, Lz, LX, dx);
        if (kEkfObserver && st == UpdateStatus::Applied && observer_) observer_->on_block_update(b, z, var, dx);
        return st;
    }

    void set_block_variance(StateBlock b, S var) {
        P_.block(b.idx, b.idx, b.dof, b.dof).diagonal().setConstant(var);
    }

    // P <- P - W^T W, X <- X - W^T LX, dx = W^T Lz (W = L^-1 HP, LX = L^-1 HX, Lz = L^-1 z).
    // Every new variance is checked first, so a rejected update leaves P and X untouched.
    template <int M>
    UpdateStatus commit(const Eigen::Matrix<S, M, State::size>& W, const Eigen::Matrix<S, M, 1>& Lz,
                        const Eigen::Matrix<S, M, StepState::size>& LX, VecN<S>& dx) {
        for (int i = 0; i < State::size; ++i) {
            if (!(P_(i, i) - W.col(i).squaredNorm() > S(0))) {
                ++counters_.rejected_negative_variance;
                return UpdateStatus::RejectedNegativeVariance;
            }
        }
        for (int i = 0; i < State::size; ++i) {
            const Eigen::Matrix<S, M, 1> wi = W.col(i);
            for (int j = i; j < State::size; ++j) {
                const S pij = P_(i, j) - wi.dot(W.col(j));
                P_(i, j) = pij;
                P_(j, i) = pij;
            }
        }
        X_ -= W.transpose().lazyProduct(LX);  // the step cross-covariance sees the same update
        clamp();
        dx = W.transpose() * Lz;
        return UpdateStatus::Applied;
    }

    // Cholesky factor L of a symmetric positive definite 3x3 S (S = L L^T), with the reciprocal
    // diagonal so that a forward substitution y = L^-1 b needs no division.
    struct Cholesky3 {
        S l10 = S(0), l20 = S(0), l21 = S(0);
        S i00 = S(0), i11 = S(0), i22 = S(0);  // 1 / l_kk
        bool factor(const Mat3<S>& Sm) {  // false when S is not positive definite
            using std::sqrt;
            const S l00sq = Sm(0, 0);
            if (!(l00sq > S(0))) return false;
            i00 = S(1) / sqrt(l00sq);
            l10 = Sm(1, 0) * i00;
            l20 = Sm(2, 0) * i00;
            const S l11sq = Sm(1, 1) - l10 * l10;
            if (!(l11sq > S(0))) return false;
            i11 = S(1) / sqrt(l11sq);
            l21 = (Sm(2, 1) - l20 * l10) * i11;
            const S l22sq = Sm(2, 2) - l20 * l20 - l21 * l21;
            if (!(l22sq > S(0))) return false;
            i22 = S(1) / sqrt(l22sq);
            return true;
        }
        Vec3<S> forward(const Vec3<S>& b) const {
            const S y0 = b.x() * i00;
            const S y1 = (b.y() - l10 * y0) * i11;
            return Vec3<S>(y0, y1, (b.z() - l20 * y0 - l21 * y1) * i22);
        }
    };

    void add_process_noise(S dt) {
        const S dt2 = dt * dt;
        const S per_group[5] = {q_gyro_ * dt2, S(0), q_accel_ * dt2, q_bg_rw_ * dt, q_ba_rw_ * dt};
        for (int g = 0; g < 5; ++g) {
            const StateBlock b = State::all[g];
            for (int i = b.idx; i < b.idx + b.dof; ++i) P_(i, i) += per_group[g];
        }
    }

    // P's two triangles replaced by their mean, in place; true when they differed.
    bool average_halves() {
        bool asymmetric = false;
        for (int i = 0; i < State::size; ++i) {
            for (int j = i + 1; j < State::size; ++j) {
                asymmetric = asymmetric || P_(i, j) != P_(j, i);
                const S m = S(0.5) * (P_(i, j) + P_(j, i));
                P_(i, j) = m;
                P_(j, i) = m;
            }
        }
        return asymmetric;
    }

    void symmetrize() {
        if (average_halves()) ++counters_.forced_symmetry;
        outside_write_ = false;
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

    MatN<S> P_ = MatN<S>::Identity();
    StepCross<S> X_ = StepCross<S>::Zero();  // E[dx s_0^T] since the step start
    StepMat<S> S0_ = StepMat<S>::Zero();     // cov(s_0)
    bool outside_write_ = false;  // P_mutable() was called since the last symmetry check
    EkfObserver<S>* observer_ = nullptr;
    S q_gyro_ = S(0), q_accel_ = S(0), q_bg_rw_ = S(0), q_ba_rw_ = S(0);
    CovarianceCounters counters_{};
    // Floors keep float round-off from driving a variance to zero; ceilings keep an
    // unobservable state (yaw, gyro-z bias) from growing without bound.
    VarianceLimits<S> limits_{
        {S(1e-12), S(1e-12), S(1e-12), S(1e-14), S(1e-12)},
        {S(10.0), S(1e8), S(1e4), S(0.25), S(25.0)}};
};

}  // namespace insole::nav
