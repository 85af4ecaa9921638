// After the mission: a fixed-interval Rauch-Tung-Striebel smoother over the navigator's 15-state
// error-state EKF (issue 23, docs/algorithms.md#smoother).
//
// The forward pass is the causal navigator itself, unchanged: the Smoother is its filter's
// EkfObserver and records, compactly, what defines the linearised problem about the navigator's own
// nominal trajectory: per predict F = transition(C, a_n, dt) and Q (as C, a_n, dt), per applied
// update its H, z, R and the correction dx the navigator injected (the error-state reset), and per
// output row the nominal state. Check-ins (known points) are extra position measurements the
// smoother alone applies (no reset: the navigator never saw them).
//
// On that record the smoother runs its own ("shadow") Kalman filter on the error relative to the
// navigator's nominal: mean m and covariance P, with the reset after every update the navigator
// applied, m <- G (m - dx), P <- G P G^T, where G = I + [dx_att x]/2 on the attitude block (the
// reset Jacobian of the left attitude error, C_true = Exp(eps) C_est; reset_jacobian() below) and I
// elsewhere. Its mean stays 0 when it sees exactly the navigator's measurements but for the
// reset's second-order terms; a check-in moves it. The backward pass is the RTS smoother in its
// Bryson-Frazier form (no inverse of a predicted covariance): an adjoint (lambda, Lambda) carried
// backwards, x_s = m - P lambda, P_s = P - P Lambda P at every point, with
//   transition x' = F x + w:   lambda <- F^T lambda,  Lambda <- F^T Lambda F
//   update z = H x + n:        lambda <- (I - K H)^T lambda - H^T S^-1 nu,
//                              Lambda <- (I - K H)^T Lambda (I - K H) + H^T S^-1 H
//   reset x <- G (x - dx):     lambda <- G^T lambda,  Lambda <- G^T Lambda G
// which is algebraically the RTS recursion A = P+ F^T (P-)^-1, m_s = m+ + A (m_s' - m-).
// The smoothed attitude composes the smoothed error with the nominal one, C_s = pade(eps_s) C.
//
// Memory: the record is about 150 bytes per 400 Hz sample (floats); the filter's covariances are
// kept only at checkpoints every `chunk_transitions` transitions, and the backward pass recomputes
// one chunk at a time forward from its checkpoint (so the shadow filter runs twice). An hour at
// 400 Hz: about 220 MB of record, 12 MB per chunk buffer.
#pragma once

#include "insole/nav/ekf.hpp"
#include "insole/nav/types.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <vector>

namespace insole::smooth {

using Mat15 = nav::MatN<double>;
using Vec15 = nav::VecN<double>;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct SmootherOptions {
    // Added position random walk (m^2 per s). 0, the default, is the navigator's own model (no
    // position process noise); tests/unit/test_smoother.cpp sets it so that the batch
    // least-squares reference can invert Q.
    double pos_process_var_m2_s = 0.0;
    std::uint32_t chunk_transitions = 2048;  // transitions per recomputed chunk of the backward pass
    // The observability-constrained ZUPT (docs/algorithms.md#smoother-oc): each ZUPT and reset the
    // navigator applied is taken with the heading direction removed from what it observes, so
    // that, as in the true system, no zero-velocity update tells the smoother anything about the
    // heading. false: the navigator's own linearisation exactly (what the batch test checks).
    bool observability_constrained = false;
};

// One output row: the nominal state of the navigator's output, replaced by the smoothed one.
struct SmoothedRow {
    std::int64_t t_us = 0;
    double p[3] = {0, 0, 0};
    float v[3] = {0, 0, 0};
    float q[4] = {1, 0, 0, 0};  // body -> nav, w x y z
    float sigma_h = 0, sigma_v = 0;  // 1-sigma, m: sqrt(var_n + var_e), sqrt(var_d)
    bool stance = false, qsf = false, navigating = false;
};

// The reset Jacobian: eps_new = G (eps_old - dx) to first order, for the attitude error after the
// nominal attitude took C <- pade(dx) C: G = I + [dx x] / 2.
Mat3 reset_jacobian(const Vec3& dx_att);

// The observability-constrained ZUPT (SmootherOptions::observability_constrained): the ZUPT's H for
// the innovation z = -v_hat, with H u = 0 for the unobservable rotation about the vertical
// u = [e_z; J p_hat; J v_hat; 0; 0], and the reset's linear part A, with A u(p, v) = u(p + dx_p,
// v + dx_v) but for the reset's tilt of e_z.
Eigen::Matrix<double, 3, 15> constrained_zupt_h(const Vec3& z);
Mat15 constrained_reset(const Vec15& dx);

// One event of the linearised problem, decoded (for the batch reference of the test).
struct LinearEvent {
    enum class Kind : std::uint8_t { Init, Transition, Update, Output };
    Kind kind = Kind::Init;
    Mat15 F = Mat15::Identity();  // Transition: x' = F x + w
    Mat15 Q = Mat15::Zero();      //   w ~ N(0, Q); Init: the prior covariance
    int rows = 0;                 // Update: z = H x + n, n ~ N(0, diag(r)) (rows 1 or 3)
    Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
    Vec3 z = Vec3::Zero(), r = Vec3::Zero();
    bool reset = false;           //   followed by x <- G (x - dx)
    Vec15 dx = Vec15::Zero();
    Mat15 G = Mat15::Identity();  //   the reset's linear part (reset_jacobian, or constrained_reset)
    std::size_t row = 0;          // Output: index of the output row
};

class Smoother final : public nav::EkfObserver<double> {
public:
    Smoother(const nav::NavConfig& cfg, SmootherOptions opt = {});

    // The navigator's filter reports here (Navigator::set_filter_observer(&smoother)).
    void on_init(const Mat15& P0) override;
    void on_predict(const Mat3& C, const Vec3& a_n, double dt) override;
    void on_block_update(nav::StateBlock b, const Vec3& z, const Vec3& var, const Vec15& dx) override;
    void on_scalar_update(const Eigen::Matrix<double, 1, 15>& h, double z, double r, const Vec15& dx) override;
    void on_reframe(const Mat3& R, const Vec3& p, const Vec3& v, double var_yaw) override;

    // After every accepted sample: its output (the nominal state the row reports).
    void output(const nav::NavOutput<double>& out);
    // A check-in now, at the state of the last output(): position p_ned with per-axis std sigma.
    // False (nothing recorded) before navigation starts.
    bool checkin(const Vec3& p_ned, const Vec3& sigma_m);

    // The last scalar update the navigator applied was a magnetic heading fix, taken against the
    // heading offset `offset` with its variance `var` (Navigator::heading_offset() before the fix).
    void heading_fix(double offset, double var);
    // Re-refer every heading fix since the last reframe to one offset, the offset filter's estimate
    // at the end of the mission (docs/algorithms.md#smoother-offset): the offset is a constant, so
    // its final estimate is its fixed-interval one, while each causal fix used the estimate of its
    // moment. z += offset_k - offset, r += var - var_k. Before smooth(); returns the fixes moved.
    std::size_t refer_heading_fixes_to(double offset, double var);

    // The backward pass; rows() then holds the smoothed rows. Once.
    void smooth();
    const std::deque<SmoothedRow>& rows() const { return rows_; }

    // The record as the linear problem it defines (before smooth(): the nominal rows).
    std::size_t event_count() const { return kinds_.size(); }
    void decode_all(std::vector<LinearEvent>& out) const;
    std::size_t transitions() const { return transitions_; }
    std::size_t record_bytes() const;  // what the record holds now, bytes

private:
    enum Kind : std::uint8_t { kInit, kPredict, kBlock, kScalar, kReframe, kOutput };
    struct PredictRec {
        float q[4];  // C as a quaternion (w x y z)
        float a[3];
        float dt;
    };
    struct BlockRec {
        float z[3], var[3], dx[15];
        std::uint8_t block;  // first state index
        std::uint8_t reset;  // 0: a check-in, no nominal jump
    };
    struct ScalarRec {
        double h[15], z, r, dx[15];
    };
    struct ReframeRec {
        double R[9], p[3], v[3], var_yaw;
    };
    struct Cursor {
        std::size_t ev = 0, pr = 0, bl = 0, sc = 0, rf = 0, out = 0;
    };
    struct Checkpoint {
        Cursor at;  // the first event of the chunk
        Vec15 m;
        Mat15 P;
    };
    struct Estimate {  // the shadow filter's (m, P) at one event of a recomputed chunk
        Vec15 m;
        Mat15 P;
    };

    // The shadow filter: one event forward from c (advanced). Before an update and at an output,
    // its (m, P) are appended to *keep when given (the backward pass needs them there).
    void forward(Cursor& c, Vec15& m, Mat15& P, std::vector<Estimate>* keep) const;
    void transition_of(const Cursor& c, Mat15& F, Mat15& Q) const;
    Vec15 block_dx(const BlockRec& b) const;
    void write_row(SmoothedRow& row, const Vec15& e, double var_n, double var_e, double var_d) const;

    nav::ErrorStateEkf<double> model_;  // Q (process_noise_diag) of the navigator's own config
    SmootherOptions opt_;
    std::deque<std::uint8_t> kinds_;
    std::deque<PredictRec> predicts_;
    std::deque<BlockRec> blocks_;
    std::deque<ScalarRec> scalars_;
    std::deque<ReframeRec> reframes_;
    std::deque<SmoothedRow> rows_;
    struct HeadingFix {
        std::size_t scalar;  // index into scalars_
        double offset, var;  // what the navigator used
    };
    std::vector<HeadingFix> heading_fixes_;  // since the last reframe
    Mat15 P0_ = Mat15::Identity();
    bool initialised_ = false, smoothed_ = false;
    std::size_t transitions_ = 0;
};

}  // namespace insole::smooth
