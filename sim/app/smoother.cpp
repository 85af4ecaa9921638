#include "smoother.hpp"

#include "insole/nav/angles.hpp"
#include "insole/nav/state_layout.hpp"
#include "insole/nav/strapdown.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace insole::smooth {

namespace State = nav::State;

namespace {

constexpr int kAtt = State::att.idx;
constexpr int kPos = State::pos.idx;
constexpr int kVel = State::vel.idx;
constexpr int kYaw = kAtt + 2;

void symmetrize(Mat15& P) { P = (0.5 * (P + P.transpose())).eval(); }

// x <- G (x - dx), P <- G P G^T (G on the attitude block only).
void reset_forward(Vec15& m, Mat15& P, const Vec15& dx) {
    const Mat3 G = reset_jacobian(dx.segment<3>(kAtt));
    m -= dx;
    m.segment<3>(kAtt) = (G * m.segment<3>(kAtt)).eval();
    P.middleRows<3>(kAtt) = (G * P.middleRows<3>(kAtt)).eval();
    P.middleCols<3>(kAtt) = (P.middleCols<3>(kAtt) * G.transpose()).eval();
}

// The observability-constrained form of a ZUPT and of a reset (docs/algorithms.md#smoother-oc).
// Rotating the whole true state about the vertical, u = [e_z; J p; J v; 0; 0] in error-state
// coordinates (J = [e_z x]), changes no zero-velocity measurement, because v = 0 there. About the
// nominal, H u = J v_hat != 0 for the ZUPT (v_hat the velocity it corrects), and every reset moves
// u (p_hat and v_hat jump), so the linearised problem holds heading information the walk does not.
// H' = H - (H u) e_yaw^T, i.e. a yaw column -J v_hat = J z (z = -v_hat), gives H' u = 0; the reset
// x <- A (x - dx) with A = G + [0; J dx_p; J dx_v; 0; 0] e_yaw^T maps u before it to u after.
Eigen::Matrix<double, 3, 15> oc_zupt_h(const Vec3& z) {
    Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
    H.block<3, 3>(0, kVel).setIdentity();
    H(0, kYaw) = -z[1];
    H(1, kYaw) = z[0];
    return H;
}

// A = G_blk + c e_yaw^T, G_blk the navigator's reset; c has four entries (J dx_p, J dx_v), so
// A P A^T and A^T L A are the navigator's form plus a rank-2 term on the yaw row and column.
Vec15 oc_reset_column(const Vec15& dx) {
    Vec15 c = Vec15::Zero();
    c[kPos] = -dx[kPos + 1];
    c[kPos + 1] = dx[kPos];
    c[kVel] = -dx[kVel + 1];
    c[kVel + 1] = dx[kVel];
    return c;
}

// The reset's linear part as a dense matrix (decode_all, for the batch reference), in the
// navigator's form or the constrained one.
Mat15 reset_matrix(const Vec15& dx, bool oc) {
    Mat15 A = Mat15::Identity();
    A.block<3, 3>(kAtt, kAtt) = reset_jacobian(dx.segment<3>(kAtt));
    if (oc) A.col(kYaw) += oc_reset_column(dx);
    return A;
}

// The adjoint through the reset, backwards: lambda <- G^T lambda, Lambda <- G^T Lambda G.
void reset_adjoint(Vec15& l, Mat15& L, const Vec15& dx) {
    const Mat3 Gt = reset_jacobian(dx.segment<3>(kAtt)).transpose();
    l.segment<3>(kAtt) = (Gt * l.segment<3>(kAtt)).eval();
    L.middleRows<3>(kAtt) = (Gt * L.middleRows<3>(kAtt)).eval();
    L.middleCols<3>(kAtt) = (L.middleCols<3>(kAtt) * Gt.transpose()).eval();
}

// The transition of one predict, F = I + E with E's four blocks (ErrorStateEkf::transition):
// (att, bg) = B, (pos, vel) = dt I, (vel, att) = A, (vel, ba) = B, B = -C dt, A = -[a_n x] dt.
struct Transition {
    Mat3 B, A;
    double dt;
    // M <- F M, rows in the order that reads every source row before it changes.
    template <typename M> void left(M& x) const {
        x.template middleRows<3>(kPos) += dt * x.template middleRows<3>(kVel);
        x.template middleRows<3>(kVel) += A * x.template middleRows<3>(kAtt) + B * x.template middleRows<3>(State::ba.idx);
        x.template middleRows<3>(kAtt) += B * x.template middleRows<3>(State::bg.idx);
    }
    // M <- F^T M: bg += B^T att, ba += B^T vel, att += A^T vel, vel += dt pos (in this order).
    template <typename M> void left_t(M& x) const {
        x.template middleRows<3>(State::bg.idx) += B.transpose() * x.template middleRows<3>(kAtt);
        x.template middleRows<3>(State::ba.idx) += B.transpose() * x.template middleRows<3>(kVel);
        x.template middleRows<3>(kAtt) += A.transpose() * x.template middleRows<3>(kVel);
        x.template middleRows<3>(kVel) += dt * x.template middleRows<3>(kPos);
    }
};

// The dense update of one scalar or 3-dof measurement (rows N of H) against the innovation nu.
template <int N>
void kalman_update(Vec15& m, Mat15& P, const Eigen::Matrix<double, N, 15>& H, const Eigen::Matrix<double, N, 1>& nu,
                   const Eigen::Matrix<double, N, 1>& r) {
    const Eigen::Matrix<double, 15, N> PHt = P * H.transpose();
    Eigen::Matrix<double, N, N> S = H * PHt;
    S.diagonal() += r;
    const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("smoother: innovation covariance not positive definite");
    const Eigen::Matrix<double, 15, N> K = llt.solve(PHt.transpose()).transpose();
    m += K * nu;
    P -= K * PHt.transpose();
    symmetrize(P);
}

// The adjoint through that update, backwards, from the filter's (m, P) before it.
template <int N>
void update_adjoint(Vec15& l, Mat15& L, const Vec15& m, const Mat15& P, const Eigen::Matrix<double, N, 15>& H,
                    const Eigen::Matrix<double, N, 1>& z, const Eigen::Matrix<double, N, 1>& r) {
    const Eigen::Matrix<double, 15, N> PHt = P * H.transpose();
    Eigen::Matrix<double, N, N> S = H * PHt;
    S.diagonal() += r;
    const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("smoother: innovation covariance not positive definite");
    const Eigen::Matrix<double, N, N> Si = llt.solve(Eigen::Matrix<double, N, N>::Identity());
    const Eigen::Matrix<double, 15, N> K = PHt * Si;
    const Eigen::Matrix<double, N, 1> nu = z - H * m;
    const Mat15 M = Mat15::Identity() - K * H;  // I - K H
    l = (M.transpose() * l - H.transpose() * (Si * nu)).eval();
    L = (M.transpose() * L * M).eval();
    L += H.transpose() * Si * H;
    symmetrize(L);
}

// The same two for a direct measurement of the 3-dof block at r (H a selection): no 15x15 product.
void block_update(Vec15& m, Mat15& P, int r, const Vec3& z, const Vec3& var) {
    Mat3 S = P.block<3, 3>(r, r);
    S.diagonal() += var;
    const Eigen::LLT<Mat3> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("smoother: innovation covariance not positive definite");
    const Eigen::Matrix<double, 15, 3> PHt = P.middleCols<3>(r);
    const Eigen::Matrix<double, 15, 3> K = llt.solve(PHt.transpose()).transpose();
    m += K * (z - m.segment<3>(r));
    P -= K * PHt.transpose();
    symmetrize(P);
}

void block_update_adjoint(Vec15& l, Mat15& L, const Vec15& m, const Mat15& P, int r, const Vec3& z, const Vec3& var) {
    Mat3 S = P.block<3, 3>(r, r);
    S.diagonal() += var;
    const Eigen::LLT<Mat3> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("smoother: innovation covariance not positive definite");
    const Mat3 Si = llt.solve(Mat3::Identity());
    const Eigen::Matrix<double, 15, 3> K = P.middleCols<3>(r) * Si;
    const Vec3 nu = z - m.segment<3>(r);
    l.segment<3>(r) -= K.transpose() * l + Si * nu;
    const Eigen::Matrix<double, 3, 15> Y = K.transpose() * L;
    const Mat3 Z = Y * K;
    L.middleRows<3>(r) -= Y;
    L.middleCols<3>(r) -= Y.transpose();
    L.block<3, 3>(r, r) += Z + Si;
    symmetrize(L);
}

// A reset forward and its adjoint backwards, in the navigator's form or the constrained one.
void reset_forward(Vec15& m, Mat15& P, const Vec15& dx, bool oc) {
    if (!oc) return reset_forward(m, P, dx);
    const Vec15 c = oc_reset_column(dx);
    const double m_yaw = m[kYaw] - dx[kYaw];
    // A P A^T = G P G^T + q c^T + c q^T + P_yy c c^T with q = G_blk P e_yaw, from P before.
    Vec15 q = P.col(kYaw);
    q.segment<3>(kAtt) = (reset_jacobian(dx.segment<3>(kAtt)) * q.segment<3>(kAtt)).eval();
    const double pyy = P(kYaw, kYaw);
    reset_forward(m, P, dx);  // G_blk (m - dx), G_blk P G_blk^T
    m += c * m_yaw;
    P += q * c.transpose() + c * q.transpose() + pyy * c * c.transpose();
    symmetrize(P);
}

void reset_adjoint(Vec15& l, Mat15& L, const Vec15& dx, bool oc) {
    if (!oc) return reset_adjoint(l, L, dx);
    const Vec15 c = oc_reset_column(dx);
    const Mat3 Gt = reset_jacobian(dx.segment<3>(kAtt)).transpose();
    // A^T l = G^T l + e_yaw (c^T l); A^T L A = G^T L G + g e_yaw^T + e_yaw g^T + (c^T L c) e_yaw e_yaw^T
    // with g = G^T (L c).
    const double cl = c.dot(l);
    Vec15 g = L * c;
    const double cLc = c.dot(g);
    g.segment<3>(kAtt) = (Gt * g.segment<3>(kAtt)).eval();
    reset_adjoint(l, L, dx);
    l[kYaw] += cl;
    L.col(kYaw) += g;
    L.row(kYaw) += g.transpose();
    L(kYaw, kYaw) += cLc;
    symmetrize(L);
}

// A recorded block update forward and backwards: a ZUPT (a velocity block the navigator applied)
// in the constrained form when oc, every other one as it was.
bool constrained_zupt(int block, bool reset, bool oc) { return oc && reset && block == kVel; }

void recorded_block_update(Vec15& m, Mat15& P, int block, const Vec3& z, const Vec3& var, bool reset, bool oc) {
    if (!constrained_zupt(block, reset, oc)) return block_update(m, P, block, z, var);
    const Eigen::Matrix<double, 3, 15> H = oc_zupt_h(z);
    const Vec3 nu = z - H * m;
    kalman_update<3>(m, P, H, nu, var);
}

// The adjoint of the constrained ZUPT, H = [0 0 I 0 0] + h e_yaw^T (h = J z): update_adjoint<3>
// with H's five non-zero columns used directly, L <- L - H^T Y - Y^T H + H^T (Y K + S^-1) H,
// Y = K^T L.
void oc_zupt_adjoint(Vec15& l, Mat15& L, const Vec15& m, const Mat15& P, const Vec3& z, const Vec3& var) {
    const Vec3 h = oc_zupt_h(z).col(kYaw);
    const Eigen::Matrix<double, 15, 3> PHt = P.middleCols<3>(kVel) + P.col(kYaw) * h.transpose();
    Mat3 S = PHt.middleRows<3>(kVel) + h * PHt.row(kYaw);
    S.diagonal() += var;
    const Eigen::LLT<Mat3> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("smoother: innovation covariance not positive definite");
    const Mat3 Si = llt.solve(Mat3::Identity());
    const Eigen::Matrix<double, 15, 3> K = PHt * Si;
    const Vec3 nu = z - m.segment<3>(kVel) - h * m[kYaw];
    const Vec3 w = K.transpose() * l + Si * nu;  // l <- l - H^T w
    l.segment<3>(kVel) -= w;
    l[kYaw] -= h.dot(w);
    const Eigen::Matrix<double, 3, 15> Y = K.transpose() * L;
    const Mat3 W = Y * K + Si;
    L.middleRows<3>(kVel) -= Y;
    L.row(kYaw) -= h.transpose() * Y;
    L.middleCols<3>(kVel) -= Y.transpose();
    L.col(kYaw) -= Y.transpose() * h;
    L.block<3, 3>(kVel, kVel) += W;
    L.block<3, 1>(kVel, kYaw) += W * h;
    L.block<1, 3>(kYaw, kVel) += h.transpose() * W;
    L(kYaw, kYaw) += h.dot(W * h);
    symmetrize(L);
}

void recorded_block_adjoint(Vec15& l, Mat15& L, const Vec15& m, const Mat15& P, int block, const Vec3& z,
                            const Vec3& var, bool reset, bool oc) {
    if (!constrained_zupt(block, reset, oc)) return block_update_adjoint(l, L, m, P, block, z, var);
    oc_zupt_adjoint(l, L, m, P, z, var);
}

}  // namespace

Mat3 reset_jacobian(const Vec3& dx_att) { return Mat3::Identity() + 0.5 * nav::skew<double>(dx_att); }

Eigen::Matrix<double, 3, 15> constrained_zupt_h(const Vec3& z) { return oc_zupt_h(z); }
Mat15 constrained_reset(const Vec15& dx) { return reset_matrix(dx, true); }

Smoother::Smoother(const nav::NavConfig& cfg, SmootherOptions opt) : opt_(opt) {
    model_.init(cfg);
    if (opt_.chunk_transitions == 0) opt_.chunk_transitions = 1;
}

void Smoother::on_init(const Mat15& P0) {
    if (initialised_) throw std::runtime_error("smoother: the navigator started twice");
    initialised_ = true;
    P0_ = P0;
    kinds_.push_back(kInit);
}

void Smoother::on_predict(const Mat3& C, const Vec3& a_n, double dt) {
    const Eigen::Quaterniond q(C);
    PredictRec r{};
    r.q[0] = static_cast<float>(q.w());
    r.q[1] = static_cast<float>(q.x());
    r.q[2] = static_cast<float>(q.y());
    r.q[3] = static_cast<float>(q.z());
    for (int i = 0; i < 3; ++i) r.a[i] = static_cast<float>(a_n[i]);
    r.dt = static_cast<float>(dt);
    predicts_.push_back(r);
    kinds_.push_back(kPredict);
    ++transitions_;
}

void Smoother::on_block_update(nav::StateBlock b, const Vec3& z, const Vec3& var, const Vec15& dx) {
    BlockRec r{};
    for (int i = 0; i < 3; ++i) {
        r.z[i] = static_cast<float>(z[i]);
        r.var[i] = static_cast<float>(var[i]);
    }
    for (int i = 0; i < 15; ++i) r.dx[i] = static_cast<float>(dx[i]);
    r.block = static_cast<std::uint8_t>(b.idx);
    r.reset = 1;
    blocks_.push_back(r);
    kinds_.push_back(kBlock);
}

void Smoother::on_scalar_update(const Eigen::Matrix<double, 1, 15>& h, double z, double r, const Vec15& dx) {
    ScalarRec s{};
    for (int i = 0; i < 15; ++i) {
        s.h[i] = h(0, i);
        s.dx[i] = dx[i];
    }
    s.z = z;
    s.r = r;
    scalars_.push_back(s);
    kinds_.push_back(kScalar);
}

void Smoother::on_reframe(const Mat3& R, const Vec3& p, const Vec3& v, double var_yaw) {
    ReframeRec f{};
    for (int i = 0; i < 9; ++i) f.R[i] = R(i / 3, i % 3);
    for (int i = 0; i < 3; ++i) {
        f.p[i] = p[i];
        f.v[i] = v[i];
    }
    f.var_yaw = var_yaw;
    reframes_.push_back(f);
    kinds_.push_back(kReframe);
    ++transitions_;
    heading_fixes_.clear();  // the fixes before were taken in the old frame, against its offset
}

void Smoother::heading_fix(double offset, double var) {
    if (scalars_.empty()) throw std::logic_error("smoother: a heading fix without a scalar update");
    // A heading fix observes the attitude alone: anything else is another scalar update (the
    // height aid's), and tagging it would move it.
    const ScalarRec& s = scalars_.back();
    for (int i = 0; i < 15; ++i)
        if ((i < kAtt || i >= kAtt + 3) && s.h[i] != 0.0)
            throw std::logic_error("smoother: the last scalar update is not a heading fix");
    heading_fixes_.push_back({scalars_.size() - 1, offset, var});
}

std::size_t Smoother::refer_heading_fixes_to(double offset, double var) {
    if (smoothed_) throw std::logic_error("smoother: refer_heading_fixes_to after smooth()");
    if (!std::isfinite(offset) || !(var >= 0.0)) return 0;
    for (const HeadingFix& f : heading_fixes_) {
        ScalarRec& s = scalars_[f.scalar];
        s.z = nav::wrap_pi(s.z + f.offset - offset);
        s.r = std::max(s.r + var - f.var, 1e-12);
    }
    return heading_fixes_.size();
}

void Smoother::output(const nav::NavOutput<double>& out) {
    SmoothedRow r;
    r.t_us = out.t_us;
    for (int i = 0; i < 3; ++i) {
        r.p[i] = out.pos[i];
        r.v[i] = static_cast<float>(out.vel[i]);
    }
    const Eigen::Quaterniond q = out.q.normalized();
    r.q[0] = static_cast<float>(q.w());
    r.q[1] = static_cast<float>(q.x());
    r.q[2] = static_cast<float>(q.y());
    r.q[3] = static_cast<float>(q.z());
    r.stance = out.stance;
    r.qsf = out.qsf;
    r.navigating = out.mode == nav::NavMode::Navigating;
    rows_.push_back(r);
    kinds_.push_back(kOutput);
}

bool Smoother::checkin(const Vec3& p_ned, const Vec3& sigma_m) {
    if (!initialised_ || rows_.empty() || !rows_.back().navigating) return false;
    BlockRec r{};
    for (int i = 0; i < 3; ++i) {
        r.z[i] = static_cast<float>(p_ned[i] - rows_.back().p[i]);
        r.var[i] = static_cast<float>(sigma_m[i] * sigma_m[i]);
    }
    r.block = static_cast<std::uint8_t>(kPos);
    r.reset = 0;
    blocks_.push_back(r);
    kinds_.push_back(kBlock);
    return true;
}

Vec15 Smoother::block_dx(const BlockRec& b) const {
    Vec15 dx;
    for (int i = 0; i < 15; ++i) dx[i] = static_cast<double>(b.dx[i]);
    return dx;
}

void Smoother::transition_of(const Cursor& c, Mat15& F, Mat15& Q) const {
    Q.setZero();
    if (kinds_[c.ev] == kPredict) {
        const PredictRec& r = predicts_[c.pr];
        const Mat3 C = Eigen::Quaterniond(r.q[0], r.q[1], r.q[2], r.q[3]).normalized().toRotationMatrix();
        const Vec3 a(r.a[0], r.a[1], r.a[2]);
        const double dt = static_cast<double>(r.dt);
        F = nav::ErrorStateEkf<double>::transition(C, a, dt);
        Q.diagonal() = model_.process_noise_diag(dt);
        Q.diagonal().segment<3>(kPos).array() += opt_.pos_process_var_m2_s * dt;
        return;
    }
    // reframe_heading: x' = Z T x + J w, T = diag(R, R, R, I, I), Z drops the yaw error (what the
    // filter knew of it), w ~ N(0, var_yaw), J = [e3; e3 x p; e3 x v; 0; 0].
    const ReframeRec& f = reframes_[c.rf];
    Mat3 R;
    for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = f.R[i];
    F.setIdentity();
    for (const nav::StateBlock b : {State::att, State::pos, State::vel}) F.block<3, 3>(b.idx, b.idx) = R;
    const int yaw = kAtt + 2;
    F.row(yaw).setZero();
    Vec15 J = Vec15::Zero();
    J[yaw] = 1.0;
    J[kPos] = -f.p[1];
    J[kPos + 1] = f.p[0];
    J[kVel] = -f.v[1];
    J[kVel + 1] = f.v[0];
    Q = f.var_yaw * J * J.transpose();
}

void Smoother::forward(Cursor& c, Vec15& m, Mat15& P, std::vector<Estimate>* keep) const {
    switch (kinds_[c.ev]) {
    case kInit:
        m.setZero();
        P = P0_;
        break;
    case kPredict: {
        const PredictRec& r = predicts_[c.pr++];
        const Mat3 C = Eigen::Quaterniond(r.q[0], r.q[1], r.q[2], r.q[3]).normalized().toRotationMatrix();
        const double dt = static_cast<double>(r.dt);
        const Transition F{-C * dt, -nav::skew<double>(Vec3(r.a[0], r.a[1], r.a[2])) * dt, dt};
        F.left(m);
        F.left(P);  // F P
        P.transposeInPlace();
        F.left(P);  // F (F P)^T = F P F^T
        symmetrize(P);
        P.diagonal() += model_.process_noise_diag(dt);
        P.diagonal().segment<3>(kPos).array() += opt_.pos_process_var_m2_s * dt;
        break;
    }
    case kReframe: {
        Mat15 F, Q;
        transition_of(c, F, Q);
        m = (F * m).eval();
        P = (F * P * F.transpose()).eval() + Q;
        symmetrize(P);
        ++c.rf;
        break;
    }
    case kBlock: {
        if (keep) keep->push_back({m, P});
        const BlockRec& b = blocks_[c.bl++];
        recorded_block_update(m, P, b.block, Vec3(b.z[0], b.z[1], b.z[2]), Vec3(b.var[0], b.var[1], b.var[2]),
                              b.reset != 0, opt_.observability_constrained);
        if (b.reset) reset_forward(m, P, block_dx(b), opt_.observability_constrained);
        break;
    }
    case kScalar: {
        if (keep) keep->push_back({m, P});
        const ScalarRec& s = scalars_[c.sc++];
        const Eigen::Matrix<double, 1, 15> h = Eigen::Map<const Eigen::Matrix<double, 1, 15>>(s.h);
        Eigen::Matrix<double, 1, 1> nu, r;
        nu(0) = s.z - h.dot(m);
        r(0) = s.r;
        kalman_update<1>(m, P, h, nu, r);
        reset_forward(m, P, Eigen::Map<const Vec15>(s.dx), opt_.observability_constrained);
        break;
    }
    case kOutput:
        if (keep) keep->push_back({m, P});
        ++c.out;
        break;
    default:
        throw std::logic_error("smoother: corrupt record");
    }
    ++c.ev;
}

void Smoother::write_row(SmoothedRow& row, const Vec15& e, double var_n, double var_e, double var_d) const {
    for (int i = 0; i < 3; ++i) {
        row.p[i] += e[kPos + i];
        row.v[i] = static_cast<float>(static_cast<double>(row.v[i]) + e[kVel + i]);
    }
    const Mat3 C = Eigen::Quaterniond(row.q[0], row.q[1], row.q[2], row.q[3]).normalized().toRotationMatrix();
    const Eigen::Quaterniond qs(nav::pade_rotation<double>(e.segment<3>(kAtt)) * C);
    row.q[0] = static_cast<float>(qs.w());
    row.q[1] = static_cast<float>(qs.x());
    row.q[2] = static_cast<float>(qs.y());
    row.q[3] = static_cast<float>(qs.z());
    row.sigma_h = static_cast<float>(std::sqrt(std::max(0.0, var_n + var_e)));
    row.sigma_v = static_cast<float>(std::sqrt(std::max(0.0, var_d)));
}

void Smoother::smooth() {
    if (smoothed_) throw std::logic_error("smoother: smooth() called twice");
    smoothed_ = true;
    // Pass 1: the shadow filter over the whole record, a checkpoint at the start and before every
    // chunk of transitions.
    std::vector<Checkpoint> cps;
    Cursor c;
    Vec15 m = Vec15::Zero();
    Mat15 P = P0_;
    cps.push_back({c, m, P});
    std::size_t n_trans = 0;
    const std::size_t n = kinds_.size();
    while (c.ev < n) {
        const std::uint8_t k = kinds_[c.ev];
        const bool trans = k == kPredict || k == kReframe;
        if (trans && n_trans > 0 && n_trans % opt_.chunk_transitions == 0) cps.push_back({c, m, P});
        forward(c, m, P, nullptr);
        if (trans) ++n_trans;
    }
    // Pass 2, backward: each chunk recomputed forward from its checkpoint, keeping (m, P) at its
    // updates and outputs, then the adjoint carried back through it (Bryson-Frazier form).
    Vec15 lam = Vec15::Zero();
    Mat15 Lam = Mat15::Zero();
    Cursor end = c;
    std::vector<Estimate> keep;
    for (std::size_t k = cps.size(); k-- > 0;) {
        Cursor f = cps[k].at;
        Vec15 mf = cps[k].m;
        Mat15 Pf = cps[k].P;
        keep.clear();
        while (f.ev < end.ev) forward(f, mf, Pf, &keep);
        Cursor b = end;
        std::size_t ki = keep.size();
        while (b.ev > cps[k].at.ev) {
            --b.ev;
            switch (kinds_[b.ev]) {
            case kInit:  // before it: the alignment's rows, not linked to the filter
                lam.setZero();
                Lam.setZero();
                break;
            case kOutput: {
                const Estimate& e = keep[--ki];
                const Eigen::Matrix<double, 15, 3> Pp = e.P.middleCols<3>(kPos);
                const Mat3 PLP = Pp.transpose() * Lam * Pp;
                write_row(rows_[--b.out], e.m - e.P * lam, e.P(kPos, kPos) - PLP(0, 0),
                          e.P(kPos + 1, kPos + 1) - PLP(1, 1), e.P(kPos + 2, kPos + 2) - PLP(2, 2));
                break;
            }
            case kBlock: {
                const BlockRec& r = blocks_[--b.bl];
                if (r.reset) reset_adjoint(lam, Lam, block_dx(r), opt_.observability_constrained);
                const Estimate& e = keep[--ki];
                recorded_block_adjoint(lam, Lam, e.m, e.P, r.block, Vec3(r.z[0], r.z[1], r.z[2]),
                                       Vec3(r.var[0], r.var[1], r.var[2]), r.reset != 0, opt_.observability_constrained);
                break;
            }
            case kScalar: {
                const ScalarRec& r = scalars_[--b.sc];
                reset_adjoint(lam, Lam, Eigen::Map<const Vec15>(r.dx), opt_.observability_constrained);
                const Estimate& e = keep[--ki];
                Eigen::Matrix<double, 1, 1> z, rr;
                z(0) = r.z;
                rr(0) = r.r;
                update_adjoint<1>(lam, Lam, e.m, e.P, Eigen::Map<const Eigen::Matrix<double, 1, 15>>(r.h), z, rr);
                break;
            }
            case kPredict: {
                const PredictRec& r = predicts_[--b.pr];
                const Mat3 C = Eigen::Quaterniond(r.q[0], r.q[1], r.q[2], r.q[3]).normalized().toRotationMatrix();
                const double dt = static_cast<double>(r.dt);
                const Transition F{-C * dt, -nav::skew<double>(Vec3(r.a[0], r.a[1], r.a[2])) * dt, dt};
                F.left_t(lam);
                F.left_t(Lam);  // F^T Lambda
                Lam.transposeInPlace();
                F.left_t(Lam);  // F^T (F^T Lambda)^T = F^T Lambda F
                symmetrize(Lam);
                break;
            }
            case kReframe: {
                --b.rf;
                Mat15 F, Q;
                transition_of(b, F, Q);
                lam = (F.transpose() * lam).eval();
                Lam = (F.transpose() * Lam * F).eval();
                break;
            }
            default:
                throw std::logic_error("smoother: corrupt record");
            }
        }
        end = cps[k].at;
    }
}

std::size_t Smoother::record_bytes() const {
    return kinds_.size() * sizeof(std::uint8_t) + predicts_.size() * sizeof(PredictRec) +
           blocks_.size() * sizeof(BlockRec) + scalars_.size() * sizeof(ScalarRec) +
           reframes_.size() * sizeof(ReframeRec) + rows_.size() * sizeof(SmoothedRow);
}

void Smoother::decode_all(std::vector<LinearEvent>& out) const {
    out.clear();
    Cursor c;
    for (; c.ev < kinds_.size(); ++c.ev) {
        LinearEvent e;
        switch (kinds_[c.ev]) {
        case kInit:
            e.kind = LinearEvent::Kind::Init;
            e.Q = P0_;
            break;
        case kPredict:
        case kReframe:
            e.kind = LinearEvent::Kind::Transition;
            transition_of(c, e.F, e.Q);
            if (kinds_[c.ev] == kPredict) ++c.pr;
            else ++c.rf;
            break;
        case kBlock: {
            const BlockRec& b = blocks_[c.bl++];
            e.kind = LinearEvent::Kind::Update;
            e.rows = 3;
            e.z = Vec3(b.z[0], b.z[1], b.z[2]);
            e.r = Vec3(b.var[0], b.var[1], b.var[2]);
            e.reset = b.reset != 0;
            if (constrained_zupt(b.block, e.reset, opt_.observability_constrained)) e.H = oc_zupt_h(e.z);
            else e.H.block<3, 3>(0, b.block).setIdentity();
            if (e.reset) {
                e.dx = block_dx(b);
                e.G = reset_matrix(e.dx, opt_.observability_constrained);
            }
            break;
        }
        case kScalar: {
            const ScalarRec& s = scalars_[c.sc++];
            e.kind = LinearEvent::Kind::Update;
            e.rows = 1;
            e.H.row(0) = Eigen::Map<const Eigen::Matrix<double, 1, 15>>(s.h);
            e.z[0] = s.z;
            e.r[0] = s.r;
            e.reset = true;
            e.dx = Eigen::Map<const Vec15>(s.dx);
            e.G = reset_matrix(e.dx, opt_.observability_constrained);
            break;
        }
        default:
            e.kind = LinearEvent::Kind::Output;
            e.row = c.out++;
            break;
        }
        out.push_back(e);
    }
}

}  // namespace insole::smooth
