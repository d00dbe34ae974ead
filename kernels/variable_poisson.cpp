#include "kernels/variable_poisson.hpp"

#include "engine/error.hpp"
#include "kernels/operators.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace pmf::kernels {

using std::numbers::pi;

VariablePoissonMethod parse_variable_poisson_method(std::string_view s) {
    if (s == "pcg") return VariablePoissonMethod::pcg;
    if (s == "splitting" || s == "dodd_ferrante") return VariablePoissonMethod::splitting;
    fail("parse_variable_poisson_method", "unknown method '", s, "'; allowed: pcg, dodd_ferrante");
}

namespace {

/// Neighbours of the x-row r along axis d ≥ 1: the rows at r ∓ e_d (wrapped when periodic) and
/// whether r is a wall row on either side.
template <int D>
struct Across {
    Index<D> lo, hi;
    bool wall_lo = false, wall_hi = false;
    Across(const Index<D>& r, int d, const std::array<int, D>& n, bool periodic) : lo(r), hi(r) {
        if (r[d] == 0) {
            if (periodic) lo[d] = n[d] - 1;
            else wall_lo = true;
        } else {
            lo[d] = r[d] - 1;
        }
        if (r[d] == n[d] - 1) {
            if (periodic) hi[d] = 0;
            else wall_hi = true;
        } else {
            hi[d] = r[d] + 1;
        }
    }
};

} // namespace

/// (−L_1)⁻¹ by real transforms with the exact symbols of the compact operator, executed
/// out-of-place (FftPlan::r2r plans out-of-place; FFTW forbids running such a plan in place).
///   periodic   R2HC / HC2R,   λ(m) = (2/h)² sin²(π m'/n),  m' = min(m, n − m)
///   neumann    DCT-I of all nodes,      λ(m) = (2/h)² sin²(π m/(2(n − 1)))
///   dirichlet  DST-I of the interior,   λ(m) = (2/h)² sin²(π (m + 1)/(2(n − 1)))
///
/// In 2D with walls on both axes the transforms go by rows instead (engine RowTransform2D, two
/// rows per complex FFT), with the symbol kept transposed (bench_solvers fft/2d/127x255/dst1/*).
template <int D>
struct FastInverse {
    Grid<D> grid;
    std::array<PoissonBoundary, D> bc;
    std::array<int, D> tn{};
    Index<D> from{};
    FftPlan fwd, bwd;
    AlignedBuffer<double> a, b, inv;
    bool by_rows = false;
    RowTransform2D rows; // by_rows: the 2D transform by rows (spectrum y fastest)

    void setup(const Grid<D>& g, const std::array<PoissonBoundary, D>& bcs, FftRigour rigour) {
        grid = g, bc = bcs;
        std::array<R2RKind, D> kf, kb;
        std::array<std::vector<double>, D> lam;
        double norm = 1;
        for (int d = 0; d < D; ++d) {
            const int n = g.n[d];
            const double c = 4 / (g.h[d] * g.h[d]);
            auto sn2 = [](double x) { return std::sin(x) * std::sin(x); };
            switch (bc[d]) {
            case PoissonBoundary::periodic:
                tn[d] = n, from[d] = 0, kf[d] = R2RKind::r2hc, kb[d] = R2RKind::hc2r, norm *= n;
                for (int m = 0; m < n; ++m) lam[d].push_back(c * sn2(pi * std::min(m, n - m) / n));
                break;
            case PoissonBoundary::neumann:
                tn[d] = n, from[d] = 0, kf[d] = kb[d] = R2RKind::dct1, norm *= 2.0 * (n - 1);
                for (int m = 0; m < n; ++m) lam[d].push_back(c * sn2(0.5 * pi * m / (n - 1)));
                break;
            default: // dirichlet
                tn[d] = n - 2, from[d] = 1, kf[d] = kb[d] = R2RKind::dst1, norm *= 2.0 * (n - 1);
                for (int m = 0; m < n - 2; ++m) lam[d].push_back(c * sn2(0.5 * pi * (m + 1) / (n - 1)));
                break;
            }
        }
        const std::span<const int> dims(tn.data(), D);
        std::size_t size = 1;
        for (int d = 0; d < D; ++d) size *= std::size_t(tn[d]);
        if constexpr (D == 2) by_rows = bc[0] != PoissonBoundary::periodic && bc[1] != PoissonBoundary::periodic;
        if (by_rows) {
            rows = RowTransform2D({kf[0], kf[D - 1]}, {tn[0], tn[D - 1]}, rigour);
        } else {
            fwd = FftPlan::r2r(dims, kf, rigour);
            bwd = FftPlan::r2r(dims, kb, rigour);
        }
        a.reset(size);
        b.reset(size);
        inv.reset(size);
        for_each_row<D>(tn, [&](const Index<D>& r) {
            std::size_t base = 0, st = 1;
            double rest = 0;
            for (int d = 0; d < D; ++d) {
                base += std::size_t(r[d]) * st;
                st *= std::size_t(tn[d]);
                if (d > 0) rest += lam[d][std::size_t(r[d])];
            }
            for (int m = 0; m < tn[0]; ++m) {
                const double l = rest + lam[0][std::size_t(m)];
                inv[base + std::size_t(m)] = l > 0 ? 1.0 / (l * norm) : 0.0;
            }
        });
        if (by_rows) { // the spectrum is y fastest there
            transpose(inv.data(), b.data(), tn[0], tn[D - 1]);
            std::copy(b.data(), b.data() + size, inv.data());
        }
    }

    /// out[co] = (−L_1)⁻¹ f[cf] on the interior (0 on Dirichlet walls; the zero mode removed).
    /// With `scale` (component cs of it, s): out = (−L_1)⁻¹(s f), then out ← −out·s if `negate`
    /// (the preconditioner's two diagonal scalings, in the copies in and out of the transform
    /// buffer rather than in passes of their own; the same operations, so the same bits).
    void solve(const MeshView<D>& f, int cf, const MeshView<D>& out, int co, const MeshView<D>* scale = nullptr, int cs = 0,
               bool negate = false) {
        for_each_row<D>(tn, [&](const Index<D>& r) {
            Index<D> src = r;
            std::size_t dst = 0, st = 1;
            for (int d = 0; d < D; ++d) src[d] += from[d], dst += std::size_t(r[d]) * st, st *= std::size_t(tn[d]);
            const real* p = f.comp(cf) + f.offset(src);
            if (scale) {
                const real* sv = scale->comp(cs) + scale->offset(src);
                for (int i = 0; i < tn[0]; ++i) a[dst + std::size_t(i)] = real(p[i] * sv[i]);
            } else {
                for (int i = 0; i < tn[0]; ++i) a[dst + std::size_t(i)] = p[i];
            }
        });
        const std::ptrdiff_t n = std::ptrdiff_t(b.size());
        if (by_rows) {
            rows.forward(a.data(), b.data());
        } else {
            fwd.execute_r2r(a.data(), b.data());
        }
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t i = 0; i < n; ++i) b[i] *= inv[i];
        if (by_rows) {
            rows.backward(b.data(), a.data());
        } else {
            bwd.execute_r2r(b.data(), a.data());
        }
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            real* q = out.comp(co) + out.offset(r);
            const real* sv = scale ? scale->comp(cs) + scale->offset(r) : nullptr;
            auto put = [&](int i, real v) {
                if (negate) v = -v;
                q[i] = sv ? v * sv[i] : v;
            };
            bool wall_row = false;
            for (int d = 1; d < D; ++d)
                wall_row = wall_row || (bc[d] == PoissonBoundary::dirichlet && (r[d] == 0 || r[d] == grid.n[d] - 1));
            if (wall_row) {
                for (int i = 0; i < grid.n[0]; ++i) put(i, real(0));
                return;
            }
            std::size_t src = 0, st = 1;
            for (int d = 1; d < D; ++d) st *= std::size_t(tn[d - 1]), src += std::size_t(r[d] - from[d]) * st;
            const int i0 = from[0], i1 = from[0] + tn[0];
            for (int i = 0; i < grid.n[0]; ++i) put(i, (i >= i0 && i < i1) ? real(a[src + std::size_t(i - i0)]) : real(0));
        });
    }
};

template <int D>
struct VariablePoisson<D>::Impl {
    Grid<D> grid;
    std::array<PoissonBoundary, D> bc;
    VariablePoissonOptions opt;
    FastInverse<D> fft; // inverts −L_1
    MeshField<D> work;  // 0 b, 1 x, 2 r, 3 z, 4 s, 5 q, 6 scaling
    std::ptrdiff_t rows = 1;
    mutable std::vector<double> row_sums;

    bool dirichlet(int d) const { return bc[d] == PoissonBoundary::dirichlet; }
    bool any_dirichlet() const {
        for (int d = 0; d < D; ++d)
            if (dirichlet(d)) return true;
        return false;
    }
    /// Dual-cell weight of a row: ½ per Neumann wall, 0 on a Dirichlet wall (a known value).
    double row_weight(const Index<D>& r) const {
        double w = 1;
        for (int d = 1; d < D; ++d)
            if (!grid.periodic[d] && (r[d] == 0 || r[d] == grid.n[d] - 1)) w *= dirichlet(d) ? 0.0 : 0.5;
        return w;
    }

    template <class F>
    double row_sum(F&& f) const {
        row_sums.resize(std::size_t(rows));
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            std::ptrdiff_t k = 0, s = 1;
            for (int d = 1; d < D; ++d) k += r[d] * s, s *= grid.n[d];
            row_sums[std::size_t(k)] = row_weight(r) * f(r);
        });
        double t = 0;
        for (double v : row_sums) t += v;
        return t;
    }

    /// Σ_i w_i a_i b_i along one x-row (x-walls weigh ½).
    double row_dot(const real* a, const real* b) const {
        const int n0 = grid.n[0];
        double s = 0;
        for (int i = 0; i < n0; ++i) s += double(a[i]) * b[i];
        if (!grid.periodic[0]) s -= (dirichlet(0) ? 1.0 : 0.5) * (double(a[0]) * b[0] + double(a[n0 - 1]) * b[n0 - 1]);
        return s;
    }

    double dot(const MeshView<D>& a, int ca, const MeshView<D>& b, int cb) const {
        return row_sum([&](const Index<D>& r) { return row_dot(a.comp(ca) + a.offset(r), b.comp(cb) + b.offset(r)); });
    }
    double total_weight() const {
        double w = 1;
        for (int d = 0; d < D; ++d) w *= grid.periodic[d] ? grid.n[d] : dirichlet(d) ? grid.n[d] - 2 : grid.n[d] - 1;
        return w;
    }
    double mean(const MeshView<D>& a, int ca) const {
        const double s = row_sum([&](const Index<D>& r) {
            const real* p = a.comp(ca) + a.offset(r);
            const int n0 = grid.n[0];
            double t = 0;
            for (int i = 0; i < n0; ++i) t += p[i];
            if (!grid.periodic[0]) t -= (dirichlet(0) ? 1.0 : 0.5) * (double(p[0]) + p[n0 - 1]);
            return t;
        });
        return s / total_weight();
    }
    void shift(const MeshView<D>& a, int ca, double by) const {
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            real* p = a.comp(ca) + a.offset(r);
            for (int i = 0; i < grid.n[0]; ++i) p[i] -= real(by);
        });
    }

    void apply(const MeshView<D>& beta, const MeshView<D>& p, int cp, const MeshView<D>& out, int co) const {
        const int n0 = grid.n[0];
        const bool per0 = grid.periodic[0];
        const real ih0 = real(1 / (grid.h[0] * grid.h[0]));
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* P = p.comp(cp) + p.offset(r);
            const real* B = beta.comp(0) + beta.offset(r);
            real* O = out.comp(co) + out.offset(r);
            if (per0) {
                for (int i = 0; i < n0; ++i) {
                    const int ip = i + 1 < n0 ? i + 1 : 0, im = i > 0 ? i - 1 : n0 - 1;
                    O[i] = ih0 * (B[i] * (P[ip] - P[i]) - B[im] * (P[i] - P[im]));
                }
            } else if (dirichlet(0)) {
                O[0] = O[n0 - 1] = 0;
                for (int i = 1; i < n0 - 1; ++i) O[i] = ih0 * (B[i] * (P[i + 1] - P[i]) - B[i - 1] * (P[i] - P[i - 1]));
            } else {
                O[0] = ih0 * 2 * B[0] * (P[1] - P[0]);
                for (int i = 1; i < n0 - 1; ++i) O[i] = ih0 * (B[i] * (P[i + 1] - P[i]) - B[i - 1] * (P[i] - P[i - 1]));
                O[n0 - 1] = -ih0 * 2 * B[n0 - 2] * (P[n0 - 1] - P[n0 - 2]);
            }
            bool fixed_row = false;
            for (int d = 1; d < D; ++d)
                fixed_row = fixed_row || (dirichlet(d) && (r[d] == 0 || r[d] == grid.n[d] - 1));
            if (fixed_row) {
                for (int i = 0; i < n0; ++i) O[i] = 0;
                return;
            }
            for (int d = 1; d < D; ++d) {
                const Across<D> a(r, d, grid.n, grid.periodic[d]);
                const real ih = real(1 / (grid.h[d] * grid.h[d]));
                const real* Pl = p.comp(cp) + p.offset(a.lo);
                const real* Ph = p.comp(cp) + p.offset(a.hi);
                const real* Bh = beta.comp(d) + beta.offset(r);   // face r + ½e_d
                const real* Bl = beta.comp(d) + beta.offset(a.lo); // face r − ½e_d
                if (a.wall_lo)
                    for (int i = 0; i < n0; ++i) O[i] += ih * 2 * Bh[i] * (Ph[i] - P[i]);
                else if (a.wall_hi)
                    for (int i = 0; i < n0; ++i) O[i] -= ih * 2 * Bl[i] * (P[i] - Pl[i]);
                else
                    for (int i = 0; i < n0; ++i) O[i] += ih * (Bh[i] * (Ph[i] - P[i]) - Bl[i] * (P[i] - Pl[i]));
            }
            if (dirichlet(0)) O[0] = O[n0 - 1] = 0;
        });
    }

    void divergence(const MeshView<D>& F, int cf, const MeshView<D>& out, int co) const {
        const int n0 = grid.n[0];
        const bool per0 = grid.periodic[0];
        const real i0 = real(1 / grid.h[0]);
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* X = F.comp(cf) + F.offset(r);
            real* O = out.comp(co) + out.offset(r);
            if (per0) {
                for (int i = 0; i < n0; ++i) O[i] = i0 * (X[i] - X[i > 0 ? i - 1 : n0 - 1]);
            } else {
                O[0] = i0 * 2 * X[0];
                for (int i = 1; i < n0 - 1; ++i) O[i] = i0 * (X[i] - X[i - 1]);
                O[n0 - 1] = -i0 * 2 * X[n0 - 2];
            }
            for (int d = 1; d < D; ++d) {
                const Across<D> a(r, d, grid.n, grid.periodic[d]);
                const real id = real(1 / grid.h[d]);
                const real* Fh = F.comp(cf + d) + F.offset(r);
                const real* Fl = F.comp(cf + d) + F.offset(a.lo);
                if (a.wall_lo)
                    for (int i = 0; i < n0; ++i) O[i] += id * 2 * Fh[i];
                else if (a.wall_hi)
                    for (int i = 0; i < n0; ++i) O[i] -= id * 2 * Fl[i];
                else
                    for (int i = 0; i < n0; ++i) O[i] += id * (Fh[i] - Fl[i]);
            }
        });
    }

    void face_gradient(const MeshView<D>& p, int cp, const MeshView<D>& out, int co) const {
        const int n0 = grid.n[0];
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* P = p.comp(cp) + p.offset(r);
            real* O = out.comp(co) + out.offset(r);
            const real i0 = real(1 / grid.h[0]);
            for (int i = 0; i < n0 - 1; ++i) O[i] = i0 * (P[i + 1] - P[i]);
            O[n0 - 1] = grid.periodic[0] ? i0 * (P[0] - P[n0 - 1]) : real(0);
            for (int d = 1; d < D; ++d) {
                const Across<D> a(r, d, grid.n, grid.periodic[d]);
                real* G = out.comp(co + d) + out.offset(r);
                if (a.wall_hi) {
                    for (int i = 0; i < n0; ++i) G[i] = 0;
                    continue;
                }
                const real* Ph = p.comp(cp) + p.offset(a.hi);
                const real id = real(1 / grid.h[d]);
                for (int i = 0; i < n0; ++i) G[i] = id * (Ph[i] - P[i]);
            }
        });
    }

    void zero_walls(const MeshView<D>& v, int c) const {
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            real* q = v.comp(c) + v.offset(r);
            bool wall_row = false;
            for (int d = 1; d < D; ++d) wall_row = wall_row || (dirichlet(d) && (r[d] == 0 || r[d] == grid.n[d] - 1));
            if (wall_row) {
                for (int i = 0; i < grid.n[0]; ++i) q[i] = 0;
            } else if (dirichlet(0)) {
                q[0] = q[grid.n[0] - 1] = 0;
            }
        });
    }
    void copy(const MeshView<D>& from, int cf, const MeshView<D>& to, int ct) const {
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* a = from.comp(cf) + from.offset(r);
            real* b = to.comp(ct) + to.offset(r);
            for (int i = 0; i < grid.n[0]; ++i) b[i] = a[i];
        });
    }
    /// y[cy] += a x[cx]
    void axpy(double a, const MeshView<D>& x, int cx, const MeshView<D>& y, int cy) const {
        const real ar = real(a);
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* p = x.comp(cx) + x.offset(r);
            real* q = y.comp(cy) + y.offset(r);
            for (int i = 0; i < grid.n[0]; ++i) q[i] += ar * p[i];
        });
    }
    /// y[cy] = x[cx] + a y[cy]
    void xpay(const MeshView<D>& x, int cx, double a, const MeshView<D>& y, int cy) const {
        const real ar = real(a);
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            const real* p = x.comp(cx) + x.offset(r);
            real* q = y.comp(cy) + y.offset(r);
            for (int i = 0; i < grid.n[0]; ++i) q[i] = p[i] + ar * q[i];
        });
    }

    /// z = L_1⁻¹ r (zero weighted mean): the FFT solver inverts −L_1.
    /// z = L_1⁻¹ r (zero weighted mean); scaled: z = s L_1⁻¹(s r) with s = β̄^{−1/2}, β̄ the mean of
    /// the coefficients on the links of each node — exact for piecewise-constant β away from the
    /// jumps, so that M⁻¹L_β differs from the identity only near them (a tight spectrum for CG).
    void precondition(const MeshView<D>& w, int cr, int cz) {
        const bool sc = opt.scaled && opt.method == VariablePoissonMethod::pcg;
        fft.solve(w, cr, w, cz, sc ? &w : nullptr, 6, true);
        if (!any_dirichlet()) shift(w, cz, mean(w, cz));
    }

    /// s = β̄^{−1/2} per node (component 6 of the work field): β̄ the mean over the node's links
    /// (2D of them, one fewer per wall the node sits on), summed axis by axis, upper link first.
    void scaling(const MeshView<D>& beta) {
        auto w = work.view();
        const int n0 = grid.n[0];
        const bool per0 = grid.periodic[0];
        for_each_row<D>(grid.n, [&](const Index<D>& r) {
            real* sv = w.comp(6) + w.offset(r);
            const real* B0 = beta.comp(0) + beta.offset(r);
            std::array<const real*, D> hi{}, lo{};
            int walls = 0;
            for (int d = 1; d < D; ++d) {
                const Across<D> a(r, d, grid.n, grid.periodic[d]);
                hi[d] = a.wall_hi ? nullptr : beta.comp(d) + beta.offset(r);
                lo[d] = a.wall_lo ? nullptr : beta.comp(d) + beta.offset(a.lo);
                walls += a.wall_hi + a.wall_lo;
            }
            for (int i = 0; i < n0; ++i) {
                const bool h0 = per0 || i < n0 - 1, l0 = per0 || i > 0;
                double sum = 0;
                if (h0) sum += B0[i];
                if (l0) sum += B0[i > 0 ? i - 1 : n0 - 1];
                for (int d = 1; d < D; ++d) {
                    if (hi[d]) sum += hi[d][i];
                    if (lo[d]) sum += lo[d][i];
                }
                const int cnt = 2 * D - walls - !h0 - !l0;
                sv[i] = real(1 / std::sqrt(sum / cnt));
            }
        });
    }

    VariablePoissonReport solve(const MeshView<D>& beta, const MeshView<D>& f, int cf, const MeshView<D>& p, int cp) {
        for (int d = 0; d < D; ++d)
            require(beta.n[d] == grid.n[d] && f.n[d] == grid.n[d] && p.n[d] == grid.n[d], "VariablePoisson::solve",
                    "axis ", d, ": meshes have ", beta.n[d], " / ", f.n[d], " / ", p.n[d], " nodes, the solver ", grid.n[d]);
        require(beta.ncomp >= D, "VariablePoisson::solve", "β needs ", D, " face components, got ", beta.ncomp);
        auto w = work.view();
        enum { B = 0, X = 1, R = 2, Z = 3, S = 4, Q = 5 };
        if (opt.scaled && opt.method == VariablePoissonMethod::pcg) scaling(beta);
        copy(f, cf, w, B);
        copy(p, cp, w, X);
        if (any_dirichlet()) {
            zero_walls(w, B); // Dirichlet walls hold the value 0: no equation there
            zero_walls(w, X);
        } else {
            shift(w, B, mean(w, B));
        }
        VariablePoissonReport rep;
        const double bnorm = std::sqrt(dot(w, B, w, B));
        if (!(bnorm > 0)) {
            for_each_row<D>(grid.n, [&](const Index<D>& r) {
                real* q = p.comp(cp) + p.offset(r);
                for (int i = 0; i < grid.n[0]; ++i) q[i] = 0;
            });
            rep.converged = true;
            return rep;
        }
        auto residual = [&] { // R = B − L X
            apply(beta, w, X, w, R);
            xpay(w, B, -1.0, w, R);
        };
        residual();
        double rnorm = std::sqrt(dot(w, R, w, R));
        if (opt.method == VariablePoissonMethod::splitting) {
            double bmax = 0;
            for_each_node<D>(grid.n, [&](const Index<D>& i) {
                for (int d = 0; d < D; ++d)
                    if (grid.periodic[d] || i[d] < grid.n[d] - 1) bmax = std::max(bmax, double(beta.at(d, i)));
            });
            for (int k = 0; k < opt.max_iterations; ++k) {
                precondition(w, R, Z);
                axpy(1.0 / bmax, w, Z, w, X);
                residual();
                ++rep.iterations;
            }
            rnorm = std::sqrt(dot(w, R, w, R));
            rep.residual = rnorm / bnorm;
            rep.converged = rep.residual <= opt.tolerance;
        } else {
            rep.residual = rnorm / bnorm;
            if (rep.residual > opt.tolerance) {
                precondition(w, R, Z);
                copy(w, Z, w, S);
                double rz = dot(w, R, w, Z);
                for (int k = 0; k < opt.max_iterations; ++k) {
                    apply(beta, w, S, w, Q);
                    const double sq = dot(w, S, w, Q);
                    if (!(sq != 0)) break;
                    const double alpha = rz / sq;
                    axpy(alpha, w, S, w, X);
                    axpy(-alpha, w, Q, w, R);
                    ++rep.iterations;
                    rnorm = std::sqrt(dot(w, R, w, R));
                    rep.residual = rnorm / bnorm;
                    if (rep.residual <= opt.tolerance) break;
                    precondition(w, R, Z);
                    const double rz_new = dot(w, R, w, Z);
                    xpay(w, Z, rz_new / rz, w, S);
                    rz = rz_new;
                }
            }
            rep.converged = rep.residual <= opt.tolerance;
        }
        if (!any_dirichlet()) shift(w, X, mean(w, X));
        copy(w, X, p, cp);
        return rep;
    }
};

template <int D>
VariablePoisson<D>::VariablePoisson(const Grid<D>& grid, const std::array<PoissonBoundary, D>& bc, VariablePoissonOptions options)
    : m(std::make_unique<Impl>()) {
    m->grid = grid;
    m->bc = bc;
    m->opt = options;
    for (int d = 0; d < D; ++d) {
        require(bc[d] != PoissonBoundary::unbounded, "VariablePoisson", "axis ", d,
                ": boundary '", to_string(bc[d]), "' (allowed: periodic, neumann, dirichlet)");
        require((bc[d] == PoissonBoundary::periodic) == grid.periodic[d], "VariablePoisson", "axis ", d,
                ": boundary '", to_string(bc[d]), "' on a ", grid.periodic[d] ? "periodic" : "non-periodic", " grid axis");
        require(grid.n[d] >= 3, "VariablePoisson", "axis ", d, " has ", grid.n[d], " nodes (at least 3)");
    }
    require(options.max_iterations >= 1, "VariablePoisson", "max_iterations ", options.max_iterations, " (at least 1)");
    m->fft.setup(grid, bc, options.rigour);
    m->work.reset(grid, 7, 0);
    for (int d = 1; d < D; ++d) m->rows *= grid.n[d];
}
template <int D>
VariablePoisson<D>::~VariablePoisson() = default;
template <int D>
VariablePoisson<D>::VariablePoisson(VariablePoisson&&) noexcept = default;
template <int D>
VariablePoisson<D>& VariablePoisson<D>::operator=(VariablePoisson&&) noexcept = default;

template <int D>
VariablePoissonReport VariablePoisson<D>::solve(const MeshView<D>& beta, const MeshView<D>& f, int cf, const MeshView<D>& p, int cp) {
    return m->solve(beta, f, cf, p, cp);
}
template <int D>
void VariablePoisson<D>::apply(const MeshView<D>& beta, const MeshView<D>& p, int cp, const MeshView<D>& out, int co) const {
    m->apply(beta, p, cp, out, co);
}
template <int D>
void VariablePoisson<D>::divergence(const MeshView<D>& F, int cf, const MeshView<D>& out, int co) const {
    m->divergence(F, cf, out, co);
}
template <int D>
void VariablePoisson<D>::face_gradient(const MeshView<D>& p, int cp, const MeshView<D>& out, int co) const {
    m->face_gradient(p, cp, out, co);
}
template <int D>
double VariablePoisson<D>::dot(const MeshView<D>& a, int ca, const MeshView<D>& b, int cb) const {
    return m->dot(a, ca, b, cb);
}
template <int D>
double VariablePoisson<D>::mean(const MeshView<D>& a, int ca) const {
    return m->mean(a, ca);
}
template <int D>
void VariablePoisson<D>::invert_constant(const MeshView<D>& f, int cf, const MeshView<D>& p, int cp) {
    m->fft.solve(f, cf, p, cp);
}
template <int D>
const Grid<D>& VariablePoisson<D>::grid() const noexcept {
    return m->grid;
}

template class VariablePoisson<1>;
template class VariablePoisson<2>;
template class VariablePoisson<3>;

} // namespace pmf::kernels
