// Magnetometer calibration (docs/algorithms.md#mag-calibration), three methods behind one interface.
// Pure functions over caller-owned arrays: no heap (fixed-size Eigen only), no exceptions.
//   Paper      2-D, levelled stance points: hard iron from averaged extremes, soft iron from the
//              major/minor axes (rotate by -alpha, scale the major axis to the minor, rotate back).
//   Ellipse    2-D, levelled stance points: algebraic conic fit with the ellipse constraint
//              4AC - B^2 = 1 (Fitzgibbon; the numerically stable Halir-Flusser split), on
//              centred, scaled points.
//   Ellipsoid  3-D, body-frame points: least-squares quadric
//              a x^2 + b y^2 + c z^2 + 2d xy + 2e xz + 2f yz + 2g x + 2h y + 2i z = 1.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <cstddef>

#include "insole/nav/mag_features.hpp"

namespace insole::nav {

enum class MagCalMethod : std::uint8_t { Paper = 0, Ellipse = 1, Ellipsoid = 2 };

enum class MagCalStatus : std::uint8_t {
    Ok = 0,
    TooFewPoints = 1,
    Degenerate = 2,  // the points do not define the shape (collinear, hyperbola, not an ellipsoid)
};

inline const char* to_string(MagCalStatus s) {
    switch (s) {
        case MagCalStatus::Ok: return "ok";
        case MagCalStatus::TooFewPoints: return "too few points";
        case MagCalStatus::Degenerate: return "degenerate fit (points do not outline an ellipse/ellipsoid)";
    }
    return "?";
}

namespace detail {

inline constexpr std::size_t kMaxExtreme = 32;

// Indices of the k (<= kMaxExtreme) largest values of key(i), i < n, into idx (in no particular
// order); returns how many (min(k, n)). One pass, no buffer beyond the k values.
template <typename S, typename Key> std::size_t top_k(std::size_t n, std::size_t k, Key key, std::size_t* idx) {
    if (k > kMaxExtreme) k = kMaxExtreme;
    if (k > n) k = n;
    S best[kMaxExtreme] = {};
    std::size_t have = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const S v = key(i);
        if (have < k) {
            best[have] = v;
            idx[have] = i;
            ++have;
            continue;
        }
        std::size_t worst = 0;
        for (std::size_t j = 1; j < k; ++j)
            if (best[j] < best[worst]) worst = j;
        if (v > best[worst]) {
            best[worst] = v;
            idx[worst] = i;
        }
    }
    return have;
}

// Mean of the k largest (sign = +1) or smallest (sign = -1) values of key(i), k <= 32.
template <typename S, typename Key> S mean_extreme(std::size_t n, std::size_t k, S sign, Key key, S* dir2 = nullptr,
                                                   const Vec2<S>* pts = nullptr) {
    std::size_t idx[kMaxExtreme] = {};
    const std::size_t have = top_k<S>(n, k, [&](std::size_t i) { return sign * key(i); }, idx);
    S sum = S(0);
    S c2 = S(0), s2 = S(0);
    for (std::size_t j = 0; j < have; ++j) {
        sum += sign * key(idx[j]);
        if (pts) {
            using detmath::atan2;
            using detmath::cos;
            using detmath::sin;
            const S th = atan2(pts[idx[j]].y(), pts[idx[j]].x());
            c2 += cos(S(2) * th);
            s2 += sin(S(2) * th);
        }
    }
    if (dir2) {
        using detmath::atan2;
        *dir2 = atan2(s2, c2) / S(2);  // axis direction, folded mod pi
    }
    return have ? sign * sum / S(have) : S(0);
}

template <typename S> Mat2<S> rot2(S a) {
    using detmath::cos;
    using detmath::sin;
    Mat2<S> r;
    r << cos(a), -sin(a), sin(a), cos(a);
    return r;
}

}  // namespace detail

// Paper 2.3: n_extreme values averaged for every extreme (the paper averages several).
template <typename S>
MagCalStatus fit_paper(const Vec2<S>* p, std::size_t n, std::size_t n_extreme, MagCalibration<S>& out) {
    if (n < 8 || n_extreme < 1) return MagCalStatus::TooFewPoints;
    const S max_x = detail::mean_extreme<S>(n, n_extreme, S(1), [&](std::size_t i) { return p[i].x(); });
    const S min_x = detail::mean_extreme<S>(n, n_extreme, S(-1), [&](std::size_t i) { return p[i].x(); });
    const S max_y = detail::mean_extreme<S>(n, n_extreme, S(1), [&](std::size_t i) { return p[i].y(); });
    const S min_y = detail::mean_extreme<S>(n, n_extreme, S(-1), [&](std::size_t i) { return p[i].y(); });
    const Vec2<S> o((max_x + min_x) / S(2), (max_y + min_y) / S(2));
    // Centred points are needed twice; recompute them on the fly (no buffer).
    struct Centred {
        const Vec2<S>* p;
        Vec2<S> o;
        Vec2<S> operator[](std::size_t i) const { return p[i] - o; }
    };
    const Centred c{p, o};
    S alpha = S(0);
    // Direction of the major axis: doubled-angle mean over the n_extreme farthest points.
    std::size_t far_idx[detail::kMaxExtreme] = {};
    const std::size_t have = detail::top_k<S>(n, n_extreme, [&](std::size_t i) { return c[i].norm(); }, far_idx);
    Vec2<S> far_pts[detail::kMaxExtreme];
    for (std::size_t j = 0; j < have; ++j) far_pts[j] = c[far_idx[j]];
    detail::mean_extreme<S>(have, have, S(1), [&](std::size_t i) { return far_pts[i].norm(); }, &alpha, far_pts);
    const S a = detail::mean_extreme<S>(n, n_extreme, S(1), [&](std::size_t i) { return c[i].norm(); });
    const S b = detail::mean_extreme<S>(n, n_extreme, S(-1), [&](std::size_t i) { return c[i].norm(); });
    if (!(a > S(0)) || !(b > S(0)) || !(b <= a)) return MagCalStatus::Degenerate;
    out = MagCalibration<S>{};
    out.planar = true;
    out.offset2 = o;
    out.matrix2 = detail::rot2(alpha) * Vec2<S>(b / a, S(1)).asDiagonal() * detail::rot2(-alpha);
    out.a = a;
    out.b = b;
    out.alpha = alpha;
    return MagCalStatus::Ok;
}

// Least-squares ellipse (Fitzgibbon / Halir-Flusser). The correction maps the ellipse onto a
// circle of the minor semi-axis radius (as the paper's scaling does).
template <typename S> MagCalStatus fit_ellipse(const Vec2<S>* p, std::size_t n, MagCalibration<S>& out) {
    if (n < 6) return MagCalStatus::TooFewPoints;
    using std::sqrt;
    Vec2<S> mu = Vec2<S>::Zero();
    for (std::size_t i = 0; i < n; ++i) mu += p[i];
    mu /= S(n);
    S var = S(0);
    for (std::size_t i = 0; i < n; ++i) var += (p[i] - mu).squaredNorm();
    const S sc = sqrt(var / S(n));
    if (!(sc > S(0))) return MagCalStatus::Degenerate;
    using M3 = Eigen::Matrix<S, 3, 3>;
    using V3 = Eigen::Matrix<S, 3, 1>;
    M3 s1 = M3::Zero(), s2 = M3::Zero(), s3 = M3::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2<S> u = (p[i] - mu) / sc;
        const V3 d1(u.x() * u.x(), u.x() * u.y(), u.y() * u.y());
        const V3 d2(u.x(), u.y(), S(1));
        s1 += d1 * d1.transpose();
        s2 += d1 * d2.transpose();
        s3 += d2 * d2.transpose();
    }
    const Eigen::FullPivLU<M3> lu3(s3);
    if (!lu3.isInvertible()) return MagCalStatus::Degenerate;
    const M3 t = -lu3.solve(s2.transpose());
    const M3 m = s1 + s2 * t;
    M3 mc;
    mc.row(0) = m.row(2) / S(2);
    mc.row(1) = -m.row(1);
    mc.row(2) = m.row(0) / S(2);
    const Eigen::EigenSolver<M3> es(mc);
    if (es.info() != Eigen::Success) return MagCalStatus::Degenerate;
    int pick = -1;
    S best = S(0);
    for (int j = 0; j < 3; ++j) {
        const V3 v = es.eigenvectors().col(j).real();
        const S cond = S(4) * v(0) * v(2) - v(1) * v(1);
        if (cond > best) {
            best = cond;
            pick = j;
        }
    }
    if (pick < 0) return MagCalStatus::Degenerate;
    const V3 a1 = es.eigenvectors().col(pick).real();
    const V3 a2 = t * a1;
    // Conic A u^2 + B uv + C v^2 + D u + E v + F = 0 in normalised coordinates.
    Mat2<S> q;
    q << a1(0), a1(1) / S(2), a1(1) / S(2), a1(2);
    const Vec2<S> lin(a2(0), a2(1));
    const Eigen::FullPivLU<Mat2<S>> lu2(q);
    if (!lu2.isInvertible()) return MagCalStatus::Degenerate;
    const Vec2<S> uc = -lu2.solve(lin) / S(2);
    const S k = uc.dot(q * uc) - a2(2);
    Mat2<S> qn = q / k;  // (u - uc)^T qn (u - uc) = 1
    // Back to uT: p = mu + sc u.
    qn /= sc * sc;
    const Eigen::SelfAdjointEigenSolver<Mat2<S>> se(qn);
    const S l0 = se.eigenvalues()(0), l1 = se.eigenvalues()(1);  // ascending: l0 <-> major axis
    if (!(l0 > S(0)) || !(l1 > S(0))) return MagCalStatus::Degenerate;
    const S a = S(1) / sqrt(l0), b = S(1) / sqrt(l1);
    const Vec2<S> major = se.eigenvectors().col(0);
    using detmath::atan2;
    S alpha = atan2(major.y(), major.x());
    const S pi = S(kPi);
    if (alpha > pi / S(2)) alpha -= pi;
    if (alpha <= -pi / S(2)) alpha += pi;
    out = MagCalibration<S>{};
    out.planar = true;
    out.offset2 = mu + sc * uc;
    out.matrix2 = detail::rot2(alpha) * Vec2<S>(b / a, S(1)).asDiagonal() * detail::rot2(-alpha);
    out.a = a;
    out.b = b;
    out.alpha = alpha;
    return MagCalStatus::Ok;
}

// 3-D ellipsoid fit over body-frame samples. The correction maps it onto a sphere whose radius is
// the geometric mean of the semi-axes.
template <typename S> MagCalStatus fit_ellipsoid(const Vec3<S>* m, std::size_t n, MagCalibration<S>& out) {
    if (n < 12) return MagCalStatus::TooFewPoints;
    using std::sqrt;
    Vec3<S> mu = Vec3<S>::Zero();
    for (std::size_t i = 0; i < n; ++i) mu += m[i];
    mu /= S(n);
    S var = S(0);
    for (std::size_t i = 0; i < n; ++i) var += (m[i] - mu).squaredNorm();
    const S sc = sqrt(var / S(n));
    if (!(sc > S(0))) return MagCalStatus::Degenerate;
    using M9 = Eigen::Matrix<S, 9, 9>;
    using V9 = Eigen::Matrix<S, 9, 1>;
    M9 ata = M9::Zero();
    V9 atb = V9::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3<S> u = (m[i] - mu) / sc;
        V9 d;
        d << u.x() * u.x(), u.y() * u.y(), u.z() * u.z(), S(2) * u.x() * u.y(), S(2) * u.x() * u.z(),
            S(2) * u.y() * u.z(), S(2) * u.x(), S(2) * u.y(), S(2) * u.z();
        ata += d * d.transpose();
        atb += d;
    }
    const Eigen::LDLT<M9> ldlt(ata);
    if (ldlt.info() != Eigen::Success) return MagCalStatus::Degenerate;
    const V9 v = ldlt.solve(atb);
    Mat3<S> q;
    q << v(0), v(3), v(4), v(3), v(1), v(5), v(4), v(5), v(2);
    const Vec3<S> g(v(6), v(7), v(8));
    const Eigen::FullPivLU<Mat3<S>> lu(q);
    if (!lu.isInvertible()) return MagCalStatus::Degenerate;
    const Vec3<S> uc = -lu.solve(g);
    const S k = S(1) + uc.dot(q * uc);
    if (!(k > S(0))) return MagCalStatus::Degenerate;
    const Mat3<S> qn = q / (k * sc * sc);
    const Eigen::SelfAdjointEigenSolver<Mat3<S>> se(qn);
    const Vec3<S> ev = se.eigenvalues();
    if (!(ev(0) > S(0))) return MagCalStatus::Degenerate;
    using detmath::cbrt;
    const S r = S(1) / sqrt(cbrt(ev(0) * ev(1) * ev(2)));
    const Vec3<S> sq(sqrt(ev(0)), sqrt(ev(1)), sqrt(ev(2)));
    out = MagCalibration<S>{};
    out.spatial = true;
    out.offset3 = mu + sc * uc;
    out.matrix3 = r * se.eigenvectors() * sq.asDiagonal() * se.eigenvectors().transpose();
    out.a = S(1) / sq(0);
    out.b = S(1) / sq(2);
    using detmath::atan2;
    out.alpha = atan2(se.eigenvectors()(1, 0), se.eigenvectors()(0, 0));
    return MagCalStatus::Ok;
}

// Heading coverage: 360 deg minus the largest circular gap between the headings, in degrees,
// on a 1-degree histogram (no sorting, no buffer).
template <typename S> S heading_coverage_deg(const S* heading_rad, std::size_t n) {
    bool bin[360] = {};
    const S two_pi = S(2) * S(kPi);
    for (std::size_t i = 0; i < n; ++i) {
        S a = wrap_pi(heading_rad[i]);
        if (a < S(0)) a += two_pi;
        int b = static_cast<int>(a / two_pi * S(360));
        if (b < 0) b = 0;
        if (b > 359) b = 359;
        bin[b] = true;
    }
    if (n == 0) return S(0);
    int longest = 0, run = 0;
    for (int i = 0; i < 720; ++i) {  // twice round for the circular gap
        if (!bin[i % 360]) {
            run = run + 1 > 360 ? 360 : run + 1;
            if (run > longest) longest = run;
        } else {
            run = 0;
        }
    }
    return S(360 - longest);
}

// The two least-squares fits in double are compiled once, in src/mag_fits.cpp of the host's
// insole_nav (which defines INSOLE_NAV_EXTERN_FITS for everything that links it): Eigen's general
// eigen-solver in fit_ellipse alone took a minute of compile time, and two minutes under the
// sanitizers, in every unit that called it (docs/notes/house.md#compile-time).
#if defined(INSOLE_NAV_EXTERN_FITS) && !defined(INSOLE_NAV_INSTANTIATE_FITS)
extern template MagCalStatus fit_ellipse<double>(const Vec2<double>*, std::size_t, MagCalibration<double>&);
extern template MagCalStatus fit_ellipsoid<double>(const Vec3<double>*, std::size_t, MagCalibration<double>&);
#endif

}  // namespace insole::nav
