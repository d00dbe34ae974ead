#include "kernels/remesh_split.hpp"

#include "engine/aligned_buffer.hpp"
#include "kernels/isa_dispatch.hpp"
#include "kernels/stencil_dispatch.hpp"

#include <omp.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <vector>

namespace pmf::kernels {

void fold_line(real* buf, int lanes, int n, int G, Ghost low, Ghost high) {
    auto at = [&](int m) { return buf + std::ptrdiff_t(m + G) * lanes; };
    // Image of entry m outside [0, n) and its sign; repeated until it lands inside.
    auto image = [&](int m, real& sign) {
        sign = 1;
        while (m < 0 || m >= n) {
            const Ghost g = m < 0 ? low : high;
            if (g == Ghost::periodic) {
                m = ((m % n) + n) % n;
            } else {
                m = m < 0 ? -m : 2 * (n - 1) - m;
                if (g == Ghost::odd) sign = -sign;
            }
        }
        return m;
    };
    for (int m = -G; m < 0; ++m) {
        real sign;
        real* dst = at(image(m, sign));
        real* src = at(m);
        for (int l = 0; l < lanes; ++l) dst[l] += sign * src[l];
    }
    for (int m = n; m < n + G; ++m) {
        real sign;
        real* dst = at(image(m, sign));
        real* src = at(m);
        for (int l = 0; l < lanes; ++l) dst[l] += sign * src[l];
    }
    if (low == Ghost::odd)
        for (int l = 0; l < lanes; ++l) at(0)[l] = 0;
    if (high == Ghost::odd)
        for (int l = 0; l < lanes; ++l) at(n - 1)[l] = 0;
}

namespace {

bool is_limited(std::string_view s) { return s == LimitedLambda2::name || s == LimitedLambda2::tvd_name; }

template <int D>
double max_abs_displacement(const MeshView<D>& d) {
    // max |δ|, or NaN if some δ is NaN (std::max would drop it).
    double m = 0;
    int nan = 0;
    const real* p = d.comp(0);
    if constexpr (D == 1) {
        for (int i = 0; i < d.n[0]; ++i) m = std::max(m, double(std::abs(p[i]))), nan |= std::isnan(p[i]);
    } else if constexpr (D == 2) {
#pragma omp parallel for reduction(max : m) reduction(| : nan) schedule(static)
        for (int j = 0; j < d.n[1]; ++j)
            for (int i = 0; i < d.n[0]; ++i) {
                const real v = p[i + j * d.stride[1]];
                m = std::max(m, double(std::abs(v)));
                nan |= std::isnan(v);
            }
    } else {
#pragma omp parallel for collapse(2) reduction(max : m) reduction(| : nan) schedule(static)
        for (int k = 0; k < d.n[2]; ++k)
            for (int j = 0; j < d.n[1]; ++j)
                for (int i = 0; i < d.n[0]; ++i) {
                    const real v = p[i + j * d.stride[1] + k * d.stride[2]];
                    m = std::max(m, double(std::abs(v)));
                    nan |= std::isnan(v);
                }
    }
    return nan ? std::nan("") : m;
}

/// Extended copies of one line: S[-2..n+1] and δ[-2..n+1] from the side rules. The displacement
/// along the axis is a normal component at a wall, hence odd there.
struct ExtendedLine {
    std::vector<double> s, d;
    int n;
    void build(const real* q, std::ptrdiff_t qs, const real* disp, std::ptrdiff_t ds, int nn, Ghost lo, Ghost hi) {
        n = nn;
        s.assign(n + 4, 0.0);
        d.assign(n + 4, 0.0);
        for (int i = 0; i < n; ++i) {
            s[i + 2] = q[i * qs];
            d[i + 2] = disp[i * ds];
        }
        for (int k = 1; k <= 2; ++k) {
            set(-k, lo, k, n - k);
            set(n - 1 + k, hi, n - 1 - k, k - 1);
        }
    }
    void set(int ghost, Ghost g, int mirror, int wrap) {
        if (g == Ghost::periodic) {
            s[ghost + 2] = s[wrap + 2];
            d[ghost + 2] = d[wrap + 2];
        } else {
            s[ghost + 2] = (g == Ghost::odd ? -1.0 : 1.0) * s[mirror + 2];
            d[ghost + 2] = -d[mirror + 2];
        }
    }
    double S(int i) const { return s[i + 2]; }
    double delta(int i) const { return d[i + 2]; }
};

/// Limiters of the limited Λ2 on one line (KERNELS.md §3): interface i−½ gets, from particle i−1's
/// fractional position afl = t − nint(t) and the slopes ΔS_k = S_{k+1} − S_k, the limiter
/// L(ΔS_{i−1}, ΔS_up, afl) with ΔS_up = ΔS_{i−2} if afl ≥ 0 else ΔS_i (SCALES' van Leer limiter, or
/// the TVD one: stencil.hpp). If `lmin`: lmin[i] ← min(lmin[i], L) where the line has a slope
/// (ΔS_{i−1} ≠ 0).
template <double (*Limiter)(double, double, double)>
void line_limiters(const ExtendedLine& e, std::vector<double>& lim, std::vector<double>* lmin) {
    lim.resize(std::size_t(e.n + 1));
    for (int i = 0; i <= e.n; ++i) {
        const int p = i - 1;
        const double t = p + e.delta(p);
        const double afl = t - std::floor(t + 0.5);
        const double ds = e.S(p + 1) - e.S(p);
        const double up = afl >= 0 ? e.S(p) - e.S(p - 1) : e.S(p + 2) - e.S(p + 1);
        lim[std::size_t(i)] = Limiter(ds, up, afl);
        if (lmin && ds != 0) (*lmin)[std::size_t(i)] = std::min((*lmin)[std::size_t(i)], lim[std::size_t(i)]);
    }
}

/// Limited Λ2 remeshing of one line with the interface limiters `lim`: particle i uses
/// L₋ = lim[i], L₊ = lim[i + 1].
void limited_line(const ExtendedLine& e, const std::vector<double>& lim, real* buf, int G) {
    for (int i = 0; i < e.n; ++i) {
        const double t = i + e.delta(i);
        const double j = std::floor(t + 0.5);
        double w[3];
        LimitedLambda2::weights(t - j, lim[std::size_t(i)], lim[std::size_t(i) + 1], w);
        for (int k = 0; k < 3; ++k) buf[int(j) - 1 + k + G] += real(w[k] * e.S(i));
    }
}

template <int D, double (*Limiter)(double, double, double)>
void limited_sweep(const SweepArgs<D>& a, int G) {
    const int ax = a.axis, n = a.q.n[ax];
    const double kappa = a.limiter_coupling;
    std::array<int, D> count = a.q.n;
    count[ax] = 1;
    std::ptrdiff_t nlines = 1;
    for (int d = 0; d < D; ++d) nlines *= count[d];
#pragma omp parallel
    {
        // every component's line and limiters first when they are coupled, one at a time otherwise
        const std::size_t held = kappa > 0 ? std::size_t(a.ncomp) : 1;
        std::vector<ExtendedLine> e(held);
        std::vector<std::vector<double>> lim(held);
        std::vector<double> lmin;
        std::vector<real> buf;
#pragma omp for schedule(static)
        for (std::ptrdiff_t l = 0; l < nlines; ++l) {
            Index<D> first{};
            std::ptrdiff_t r = l;
            for (int d = 0; d < D; ++d) {
                first[d] = int(r % count[d]);
                r /= count[d];
            }
            const real* disp = a.disp.comp(0) + a.disp.offset(first);
            auto line = [&](int c) { return a.q.comp(c) + a.q.offset(first); };
            auto prepare = [&](int c, std::size_t k) {
                e[k].build(line(c), a.q.stride[ax], disp, a.disp.stride[ax], n, a.rules[c][0], a.rules[c][1]);
                line_limiters<Limiter>(e[k], lim[k], kappa > 0 ? &lmin : nullptr);
            };
            if (kappa > 0) {
                lmin.assign(std::size_t(n + 1), std::numeric_limits<double>::infinity());
                for (int c = 0; c < a.ncomp; ++c) prepare(c, std::size_t(c));
            }
            for (int c = 0; c < a.ncomp; ++c) {
                const std::size_t k = kappa > 0 ? std::size_t(c) : 0;
                if (kappa == 0) prepare(c, 0);
                else // lmin = ∞: no component has a slope there; where this one has none, its own L is arbitrary
                    for (std::size_t i = 0; i <= std::size_t(n); ++i)
                        if (lmin[i] != std::numeric_limits<double>::infinity()) lim[k][i] -= kappa * (lim[k][i] - lmin[i]);
                buf.assign(std::size_t(n + 2 * G), real(0));
                limited_line(e[k], lim[k], buf.data(), G);
                fold_line(buf.data(), 1, n, G, a.rules[c][0], a.rules[c][1]);
                real* q = line(c);
                for (int i = 0; i < n; ++i) q[i * a.q.stride[ax]] = buf[std::size_t(i + G)];
            }
        }
    }
}

struct Scratch {
    AlignedBuffer<real> buf;
};
thread_local Scratch t_scratch;

} // namespace

template <int D>
void line_displacement(const Grid<D>& g, const MeshView<D>& u, int cu, int axis, double tau, const MeshView<D>& disp) {
    require(axis >= 0 && axis < D, "line_displacement", "axis ", axis);
    const int n = g.n[axis];
    const double h = g.h[axis];
    const bool periodic = g.periodic[axis];
    const std::ptrdiff_t su = u.stride[axis], sd = disp.stride[axis];
    std::array<int, D> count = g.n;
    count[axis] = 1;
    std::ptrdiff_t lines = 1;
    for (int d = 0; d < D; ++d) lines *= count[d];
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t l = 0; l < lines; ++l) {
        Index<D> first{};
        std::ptrdiff_t r = l;
        for (int d = 0; d < D; ++d) first[d] = int(r % count[d]), r /= count[d];
        const real* ul = u.comp(cu) + u.offset(first);
        real* dl = disp.comp(0) + disp.offset(first);
        auto at = [&](int k) {
            if (periodic) k = ((k % n) + n) % n;
            else k = std::clamp(k, 0, n - 1);
            return double(ul[k * su]);
        };
        for (int i = 0; i < n; ++i) {
            const double s = i + 0.5 * tau * ul[i * su] / h;
            const double j = std::floor(s);
            double w[4];
            MPrime4::weights(s - j, w);
            double v = 0;
            for (int k = 0; k < 4; ++k) v += w[k] * at(int(j) - 1 + k);
            dl[i * sd] = real(tau * v / h);
        }
    }
}

template <int D>
int check_sweep_shapes(std::string_view stencil, const SweepArgs<D>& a, std::string_view where) {
    const int r = is_limited(stencil) ? 1 : dispatch_stencil(stencil, []<class S>() { return reach<S>; }, where);
    require(a.axis >= 0 && a.axis < D, where, "axis ", a.axis, " (allowed 0..", D - 1, ")");
    require(a.ncomp >= 1 && a.ncomp <= max_fields, where, "ncomp = ", a.ncomp, " (allowed 1..", max_fields, ")");
    require(a.q.data && a.disp.data, where, "empty mesh view");
    require(a.limiter_coupling >= 0 && a.limiter_coupling <= 1, where, "limiter_coupling = ", a.limiter_coupling,
            " (allowed 0..1)");
    require(a.limiter_coupling == 0 || is_limited(stencil), where, "limiter_coupling = ", a.limiter_coupling,
            " with ", stencil, ": only the limited Λ2 has limiters");
    require(a.q.ncomp >= a.ncomp, where, "q has ", a.q.ncomp, " components, ", a.ncomp, " requested");
    for (int d = 0; d < D; ++d)
        require(a.q.n[d] == a.disp.n[d], where, "q and disp differ on axis ", d, ": ", a.q.n[d], " vs ", a.disp.n[d]);
    bool periodic = true;
    for (int c = 0; c < a.ncomp; ++c) {
        const auto [lo, hi] = a.rules[c];
        require((lo == Ghost::periodic) == (hi == Ghost::periodic), where, "component ", c,
                ": periodic on one side of axis ", a.axis, " only");
        periodic = periodic && lo == Ghost::periodic;
    }
    const int n = a.q.n[a.axis];
    // Periodic lines may wrap once around; between walls the margin must stay inside the line.
    return periodic ? r + 2 + n : n - 1;
}

template <int D>
int check_sweep(std::string_view stencil, const SweepArgs<D>& a, std::string_view where) {
    const int cap = check_sweep_shapes(stencil, a, where);
    const int r = is_limited(stencil) ? 1 : dispatch_stencil(stencil, []<class S>() { return reach<S>; }, where);
    const double dmax = max_abs_displacement(a.disp);
    require(std::isfinite(dmax), where, "non-finite displacement along axis ", a.axis);
    const int G = r + int(std::ceil(dmax)) + 2;
    require(G <= cap, where, "displacement of ", dmax, " cells is too large for the ", a.q.n[a.axis], " nodes of axis ",
            a.axis, cap < a.q.n[a.axis] ? " between its walls" : "");
    return G;
}

template <int D>
void remesh_sweep(std::string_view stencil, const SweepArgs<D>& a, Isa isa) {
    if (stencil == LimitedLambda2::name)
        return limited_sweep<D, LimitedLambda2::limiter>(a, check_sweep(stencil, a, "remesh_sweep"));
    if (stencil == LimitedLambda2::tvd_name)
        return limited_sweep<D, LimitedLambda2::limiter_tvd>(a, check_sweep(stencil, a, "remesh_sweep"));
    const int cap = check_sweep_shapes(stencil, a, "remesh_sweep");
    const int id = stencil_id(stencil, "remesh_sweep");
    const int n = a.q.n[a.axis];
    constexpr int wmax = 16;
    const std::size_t per = (std::size_t(a.ncomp) * (n + 2 * cap + wmax) * wmax + 15) / 16 * 16;
    const std::size_t total = per * std::size_t(omp_get_max_threads());
    if (t_scratch.buf.size() < total) t_scratch.buf.reset(total);
    const std::size_t bad =
        dispatch_isa<SplitRemeshKernel, D>(isa, [&]<class K>() { return K::sweep(id, a, cap, t_scratch.buf.data(), per); });
    if (bad != ~std::size_t(0)) {
        check_sweep(stencil, a, "remesh_sweep"); // names the displacement and the limit
        fail("remesh_sweep", "line ", bad, " has a displacement the sweep cannot take");
    }
}
template <int D>
void remesh_sweep(std::string_view stencil, const SweepArgs<D>& a) {
    remesh_sweep(stencil, a, active_isa());
}

#define PMF_INSTANTIATE(D)                                                                                   \
    template int check_sweep_shapes<D>(std::string_view, const SweepArgs<D>&, std::string_view);            \
    template void line_displacement<D>(const Grid<D>&, const MeshView<D>&, int, int, double, const MeshView<D>&); \
    template int check_sweep<D>(std::string_view, const SweepArgs<D>&, std::string_view);                   \
    template void remesh_sweep<D>(std::string_view, const SweepArgs<D>&, Isa);                             \
    template void remesh_sweep<D>(std::string_view, const SweepArgs<D>&);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf::kernels
